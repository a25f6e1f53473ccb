"""Stage 6, experiments (JSBSim's ``input_output/``): scripted runs from TOML
or Python, recorded channels, batches, campaigns on Dask (sweeps and Monte Carlo with
statistics: :mod:`hla_mj.experiments.campaign`), videos and response plots.

Takes in: an experiment (vehicle, trim, controller, inputs, gusts,
turbulence, recording, products), from a file or a dict.
Gives out: a run folder (``summary.json``, Parquet channels, plots, video) and
:class:`~hla_mj.experiments.runner.Result`.
May import: :mod:`hla_mj.analysis` and below.
"""
