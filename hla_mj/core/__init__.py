"""Stage 0, the base every stage stands on: units, frames, small math, the
hull's profile geometry, parameter validation, progress and plotting helpers.

Takes in: nothing of hla_mj's.
Gives out: unit constants (:mod:`~hla_mj.core.units`), axis conversions between
MuJoCo's z-up world and the paper's body axes (:mod:`~hla_mj.core.frames`),
``cross3``/``skew`` (:mod:`~hla_mj.core.mathutil`), the meridian profile
(:mod:`~hla_mj.core.geometry`), ``ParameterError`` and the typed TOML readers
(:mod:`~hla_mj.core.validation`), headless matplotlib (:mod:`~hla_mj.core.plotting`)
and progress bars (:mod:`~hla_mj.core.progress`).
May import: the standard library, numpy, matplotlib (lazily). No other hla_mj stage.
"""
