"""Stage 2, the vehicle: its definition file read into SI parameters, and the
MuJoCo model built from it with ``mjSpec``.

Takes in: a vehicle folder (``vehicle.toml`` beside its MJCF skeleton, as in
``models/bqr``) and a configuration name.
Gives out: :class:`~hla_mj.vehicle.definition.Vehicle` (masses, geometry,
apparent mass, every force model's parameter object, the sling) and
:func:`~hla_mj.vehicle.mjcf.build_model` (an ``MjModel`` with the hull, four
LPUs, vee-tail sites, payload and cable tendons; the ctrl channels ``CTRL_NAMES``).
May import: :mod:`hla_mj.forces` (each model reads its own table, as JSBSim's
models parse their own elements) and :mod:`hla_mj.core`.
"""
from hla_mj.vehicle.definition import CONFIGURATIONS, Vehicle, default_vehicle_path, load_vehicle

__all__ = ["CONFIGURATIONS", "Vehicle", "default_vehicle_path", "load_vehicle"]
