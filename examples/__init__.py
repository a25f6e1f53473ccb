"""The shipped examples, installed as ``hla_mj.examples`` (package data: see
:mod:`hla_mj.experiments.examples` and ``hla-mj examples``). Not code to import."""
