"""The ground under the ship: its MuJoCo contact, for operations near the ground.

In flight the ground is scenery (contacts are disabled in the vehicle's MJCF).
Ground operations (payload pickup, set-down and release; a ship flown into the
ground) turn contact on with :func:`enable_ground_contact`:

* the scene's ground plane (``scene.xml``, geom ``ground``, the world plane
  z = 0) collides with the container and with the vehicle's hard parts: the
  envelope, the tail panels, the LPU nacelles, masts, outriggers and rotor
  discs;
* the container does not collide with the vehicle (the sling keeps them
  apart; a contact between them is not a load path the model represents);
* contact parameters (friction, MuJoCo's ``solref`` time constant and damping
  ratio, and the depth over which the contact's impedance builds up, MuJoCo's
  ``solimp``) come from the vehicle file's ``[ground]`` table, each with its source.

The transition depth (``contact_transition_ft``) makes the contact force a
smooth function of the penetration: MuJoCo's impedance rises from zero at first
touch to its full 0.95 over that depth (``solimp = (0, 0.95, depth, 0.5, 2)``;
MuJoCo's documentation, *Modeling, Impedance*: completely smooth dynamics need
``solimp[0] = 0``). MuJoCo's
default (0.9 at first touch, over 1 mm) switches nearly the whole force on as a
corner touches, inside an RK4 step: a rocking container's corner contacts then
do not converge with the step. Without the field, MuJoCo's default is kept.

The container has no apparent mass in hla_mj (its added mass is negligible,
about 1 % of its 40,000 lb), and its free joint does not share a degree of
freedom with the hull, so MuJoCo's contact solver gives the container's exact
constrained motion. A hull that touches the ground meets a contact that sees the
hull's apparent mass too: it is in MuJoCo's own mass matrix, which the contact
solver works with (:mod:`hla_mj.simulation.apparent_mass`).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

from hla_mj.core import units
from hla_mj.core.validation import ParameterError, get_float, get_table

__all__ = ["GroundParams", "ground_params", "enable_ground_contact", "GROUND_GEOM", "VEHICLE_CONTACT_GEOMS"]

#: The scene's ground plane geom (world z = 0).
GROUND_GEOM = "ground"
#: Geoms of the vehicle that touch the ground: the envelope, tail panels and LPU parts.
VEHICLE_CONTACT_GEOMS = ("envelope", "tail_right_panel", "tail_left_panel",
                         *(f"lpu{i}_{p}" for i in range(1, 5)
                           for p in ("nacelle", "mast", "outrigger", "rotor_disc")))
#: contype/conaffinity bits: the vehicle 1, the container 2; the ground accepts both.
_VEHICLE_BIT, _CONTAINER_BIT = 1, 2


@dataclass(frozen=True)
class GroundParams:
    """Contact of the ground with the container and the vehicle (SI).

    Attributes
    ----------
    friction : float
        Sliding friction coefficient, container (steel) on the ground.
    time_constant : float
        MuJoCo ``solref[0]``, s: the contact's stiffness as a time constant.
    damping_ratio : float
        MuJoCo ``solref[1]``.
    timestep : float or None
        The physics step while ground contact is modelled, s (``timestep_s``;
        default: the vehicle's ``[simulation]`` step). A contact is stiffer and
        faster than any flight mode, so a vehicle may resolve it with a finer
        step than free flight needs.
    transition : float or None
        m (``contact_transition_ft``): the depth over which the contact's
        impedance rises from zero at first touch to 0.95 (:attr:`solimp`);
        None keeps MuJoCo's default solimp.
    """
    friction: float = 0.5
    time_constant: float = 0.02
    damping_ratio: float = 1.0
    timestep: float | None = None
    transition: float | None = None

    @property
    def solimp(self) -> list[float] | None:
        """MuJoCo ``solimp`` of the contact (None: MuJoCo's default)."""
        if self.transition is None:
            return None
        return [0.0, 0.95, self.transition, 0.5, 2.0]


def ground_params(vehicle) -> GroundParams:
    """The vehicle file's ``[ground]`` table (defaults where it has none)."""
    t = get_table(vehicle.toml, "ground", "") if "ground" in vehicle.toml else {}
    dt = get_float(t, "timestep_s", "ground", lo=1e-4, hi=0.05, default=vehicle.timestep, unit="s")
    try:
        tc = get_float(t, "contact_time_constant_s", "ground", lo=2.0 * dt, hi=1.0, unit="s",
                       default=max(GroundParams.time_constant, 2.0 * dt))
    except ParameterError as e:
        raise ParameterError(f"{e} (at least two steps of ground.timestep_s = {dt:g} s: MuJoCo "
                             f"would otherwise raise it to two steps itself)") from None
    p = GroundParams(
        timestep=dt,
        friction=get_float(t, "friction", "ground", lo=0.0, hi=2.0, default=GroundParams.friction),
        time_constant=tc,
        damping_ratio=get_float(t, "contact_damping_ratio", "ground", lo=0.1, hi=10.0,
                                default=GroundParams.damping_ratio),
        transition=(None if t.get("contact_transition_ft") is None else
                    get_float(t, "contact_transition_ft", "ground", lo=0.001, hi=1.0, unit="ft") * units.FT))
    return p


def enable_ground_contact(spec: mujoco.MjSpec, vehicle) -> None:
    """Turn on contact between the ground plane and the container and vehicle, at the
    ground-contact step (``[ground] timestep_s``).

    Parameters
    ----------
    spec : mujoco.MjSpec
        A vehicle spec built with its scene (the ground plane must exist).
    vehicle : Vehicle
        Source of the ``[ground]`` parameters.
    """
    p = ground_params(vehicle)
    try:
        ground = spec.geom(GROUND_GEOM)
    except Exception:
        ground = None
    if ground is None:
        raise ParameterError(f"ground contact needs the scene's ground plane (a geom named {GROUND_GEOM!r} "
                             "in scene.xml)")
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.option.timestep = p.timestep       # [ground] timestep_s: the step while contact is on
    solref = [p.time_constant, p.damping_ratio]
    solimp = p.solimp
    ground.contype = 0
    ground.conaffinity = _VEHICLE_BIT | _CONTAINER_BIT
    ground.friction = [p.friction, 0.005, 0.0001]
    ground.solref = solref
    if solimp is not None:
        ground.solimp = solimp
    for name in VEHICLE_CONTACT_GEOMS:
        g = spec.geom(name)
        if g is not None:
            g.contype, g.conaffinity = _VEHICLE_BIT, 0
            g.solref = solref
            if solimp is not None:
                g.solimp = solimp
    box = spec.geom("container")
    if box is not None:
        box.contype, box.conaffinity = _CONTAINER_BIT, 0
        box.friction = [p.friction, 0.005, 0.0001]
        box.solref = solref
        if solimp is not None:
            box.solimp = solimp
        # Contact pairs combine solref, solimp and friction by MuJoCo's mixing rules (geom
        # priorities equal): both geoms carry the same values, so the pair uses them.
