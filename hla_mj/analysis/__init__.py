"""Stage 5, analysis (JSBSim's ``initialization/``): trim, linearization,
modes, closed-loop roots, performance, control effectiveness, sling closed forms.

Takes in: an :class:`~hla_mj.simulation.airship.Airship` (or a vehicle and
configuration) and a flight condition.
Gives out: operating points (:mod:`~hla_mj.analysis.trim`), state-space models
in the paper's states (:mod:`~hla_mj.analysis.linearize`), named modes and
speed sweeps (:mod:`~hla_mj.analysis.modes`, :mod:`~hla_mj.analysis.sweep`),
closed-loop systems (:mod:`~hla_mj.analysis.closed_loop`), power and crosswind
curves (:mod:`~hla_mj.analysis.performance`), the vehicle summary
(:mod:`~hla_mj.analysis.info`) and their plots.
May import: :mod:`hla_mj.control` and below. Never the paper: nothing here
knows a published number.
"""
