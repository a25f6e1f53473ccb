"""Stage 4, flight control: the paper's six-loop attitude-command,
attitude-hold system (JSBSim's ``models/flight_control``).

Takes in: the controller file (``controller.toml`` in the vehicle folder) and,
at run time, the ship's state (MuJoCo ``qpos``/``qvel``).
Gives out: :class:`~hla_mj.control.fcs.FlightControlSystem` (sensors, schedules,
P + I loops with limits, crossfeeds; writes the six mixer commands at its own
sample rate), its parameters (:mod:`~hla_mj.control.controller_file`) and its
linear controller matrices.
May import: :mod:`hla_mj.simulation` and below. Closed-loop analysis lives in
:mod:`hla_mj.analysis.closed_loop`.
"""
