"""The adapter between MuJoCo and hla_mj's force models.

:class:`Airship` owns one ``MjModel``/``MjData`` pair built from a vehicle
definition and injects every model force through MuJoCo's control callback
(``mjcb_control``), which runs inside ``mj_forward`` after the position and
velocity stages and before the accelerations are computed:

1. kinematics: the hull's body-axis velocity and rates, the velocity of each
   component point (hull c.v., two tail panels, four rotor hubs, four
   propeller hubs, the rigid payload) relative to the local air (the wind
   field evaluated at each point, plus the gust ``ctrl`` channels);
2. the force models (``hla_mj.forces``, written once as compiled functions);
3. buoyancy at the c.v.; cable tensions through the tendon Jacobian;
4. the hull's apparent mass ``A = J^T M_A J`` added into MuJoCo's own mass
   matrix ``mjData.M`` (re-factorized) in the callback
   (:mod:`hla_mj.simulation.apparent_mass`): MuJoCo's accelerations are those of
   ``M + A`` in the same step (never a force lagged by a step), for its smooth
   dynamics and its constraint solver alike, and ``mjd_transitionFD`` sees it too.

On the mast (``config="moored"``) the nose coupling is MuJoCo's equality
constraint (a ``connect``, made nearly hard by its ``solimp``), solved by MuJoCo
with ``M + A`` like the ground's contacts; the masthead load is that constraint
force (:meth:`Airship.mast_force`).

Everything goes into ``qfrc_passive`` by assignment (MuJoCo's own passive
forces are absent from these models: no joint springs or dampers, tendon
stiffness and damping zero, fluid model off; checked at set-up). Because it
is an assignment, re-running the callback, as finite differencing does on
every perturbation, never double-counts.

Frames: MuJoCo world z up and body y left, z up; the force models use the
paper's body axes (x fwd, y right, z down). Both differ by flipping y and z
(:mod:`hla_mj.core.frames`).

One implementation computes the forces: :func:`hla_mj.simulation.kernel.evaluate`,
calling the models of :mod:`hla_mj.forces` and :mod:`hla_mj.atmosphere`. It has two
routes. The default, ``kernel="native"``, is the compiled callback
(:data:`hla_mj.simulation.kernel.kernel`) installed as MuJoCo's callback itself (no
Python inside ``mj_step``). ``kernel="python"`` calls the same compiled evaluation from
a Python callback (``NativeForces.evaluate``): for debugging (with
``NUMBA_DISABLE_JIT=1`` it runs as plain Python) and for a user's own Python wind
disturbance, which switches a vehicle to it with a warning naming it.

The callback is global in MuJoCo. While only native-route vehicles are alive
the compiled callback is installed directly and routes each call by its ``mjModel``;
while a Python-route vehicle is alive a Python dispatcher routes each call
to the :class:`Airship` owning that ``MjData`` (which calls the compiled callback for a
native one), so many vehicles of either kind can live in one process.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from hla_mj.atmosphere.wind import WindField
from hla_mj.core import units
from hla_mj.core.frames import S, euler_from_R
from hla_mj.forces.tail import tail_panel_geometry
from hla_mj.simulation import limits
from hla_mj.simulation.apparent_mass import generalized_A, hull_block_index, needs_projection
from hla_mj.simulation.ground_ops import SlingAndGround
from hla_mj.simulation.kernel_layout import USERDATA_SIZE
from hla_mj.simulation.points import _FLIP, P_TAIL
from hla_mj.vehicle.definition import Vehicle, load_vehicle
from hla_mj.vehicle.mjcf import CTRL_NAMES, MOORING_EQUALITY, build_spec, compile_spec, state_actuators
from hla_mj.vehicle.mooring import MooringDef, load_mooring

__all__ = ["Airship", "SimulationDiverged", "ComponentLoads", "KERNELS", "default_kernel",
           "set_default_kernel"]

N_CMD, N_CTL, N_GUST = 6, 16, 6


_SIMS: dict[int, "Airship"] = {}
_INSTALLED = [None]        # which callback is installed: "native", "dispatch"
#: Routes of the one force implementation (:func:`hla_mj.simulation.kernel.evaluate`):
#: "native" (MuJoCo calls the compiled callback, the default) or "python" (a Python
#: ``mjcb_control`` calls the same function: for debugging, with ``NUMBA_DISABLE_JIT=1``
#: line by line, and for a user's own Python wind disturbances). "reference", the name of
#: the numpy path the one implementation replaced (issue 24), is taken as "python".
KERNELS = ("native", "python")
_ALIASES = {"reference": "python"}
_DEFAULT_KERNEL = [None]


def default_kernel() -> str:
    """The kernel an :class:`Airship` gets without ``kernel=``: the one set by
    :func:`set_default_kernel`, else the environment variable ``HLA_MJ_KERNEL``, else
    "native"."""
    import os
    k = _DEFAULT_KERNEL[0] or os.environ.get("HLA_MJ_KERNEL") or "native"
    k = _ALIASES.get(k, k)
    if k not in KERNELS:
        raise ValueError(f"HLA_MJ_KERNEL: {k!r} is not one of {list(KERNELS)}")
    return k


def set_default_kernel(kernel: str | None) -> None:
    """Set the process-wide default kernel ("native", "reference"; None: back to the
    environment's / "native"). Vehicles built inside experiments, trims, sweeps and
    ``reproduce`` use it."""
    kernel = _ALIASES.get(kernel, kernel)
    if kernel is not None and kernel not in KERNELS:
        raise ValueError(f"kernel: {kernel!r} is not one of {list(KERNELS)}")
    _DEFAULT_KERNEL[0] = kernel


def _dispatch(m, d) -> None:
    sim = _SIMS.get(id(d))
    if sim is not None:
        if sim._native is not None:
            sim._native_call(m._address, d._address)
        else:
            sim._forces.evaluate(m, d)


def _install() -> None:
    """Install the callback the live vehicles need: the kernel itself while every one
    is kernel-mode, else the Python dispatcher."""
    cur = mujoco.get_mjcb_control()
    ours = cur is None or cur is _dispatch or getattr(cur, "_hla_mj_kernel", False)
    if not ours:
        raise RuntimeError("another mjcb_control callback is installed; hla_mj needs MuJoCo's "
                           "control callback for its forces")
    want, name = _dispatch, "dispatch"
    if all(s._native is not None for s in _SIMS.values()) and _SIMS:
        from hla_mj.simulation.kernel import kernel
        want, name = kernel.ctypes, "native"
        want._hla_mj_kernel = True
    if cur is not want:
        mujoco.set_mjcb_control(want)
    _INSTALLED[0] = name




def _act_dyn_python(m, d, i):
    from hla_mj.simulation.kernel_layout import N_CTRL, U_ACT_DOT
    return d.userdata[U_ACT_DOT + i - N_CTRL]


def _install_act_dyn() -> None:
    """Install MuJoCo's activation-dynamics callback for the drive trains' states
    (:data:`hla_mj.simulation.kernel.act_dyn`, native; it serves every vehicle, on either
    route). Under ``NUMBA_DISABLE_JIT`` a Python function that reads the same rates."""
    cur = mujoco.get_mjcb_act_dyn()
    if cur is not None and not getattr(cur, "_hla_mj_kernel", False) and cur is not _act_dyn_python:
        raise RuntimeError("another mjcb_act_dyn callback is installed; hla_mj's drive train "
                           "needs MuJoCo's activation-dynamics callback for its states")
    from hla_mj.simulation.kernel import act_dyn
    want = getattr(act_dyn, "ctypes", None)
    if want is None:
        want = _act_dyn_python
    else:
        want._hla_mj_kernel = True
    if cur is not want:
        mujoco.set_mjcb_act_dyn(want)


class _Switches(dict):
    """The ``enable`` dict of an :class:`Airship`: assigning an item updates the kernel."""

    def __init__(self, ship, **kw):
        super().__init__(**kw)
        self._ship = ship

    def __setitem__(self, key, value):
        if key not in self:
            raise KeyError(f"enable: {key!r} is not one of {list(self)}")
        super().__setitem__(key, bool(value))
        if getattr(self._ship, "_forces", None) is not None:
            self._ship._forces.set_enable()


class SimulationDiverged(RuntimeError):
    """The simulation left the physical range; carries the time and state."""

    def __init__(self, message: str, time_s: float, state: dict, out_of_range: dict | None = None):
        super().__init__(message)
        self.time_s = time_s
        self.state = state
        #: ``{variable: (value, bound)}`` outside the range (:mod:`hla_mj.simulation.limits`).
        self.out_of_range = dict(out_of_range or {})


@dataclass
class ComponentLoads:
    """The loads of the last callback evaluation (SI, paper body axes).

    Attributes are references to arrays updated in place each evaluation:
    copy them to keep a value.
    """
    v_rel_b: np.ndarray          #: (n_points, 3) m/s, point velocity relative to air
    force_b: np.ndarray          #: (n_points, 3) N, force at each point
    moment_b: np.ndarray         #: (n_points, 3) N m, moment at each point (about it)
    controls: np.ndarray         #: (16,) rad, after clipping
    clipped: np.ndarray          #: (16,) int8, +1 upper / -1 lower limit hit
    rotor: Any = None            #: the rotor model's output (thrust, power, flapping, ...)
    propeller: Any = None        #: the propeller model's output
    cable_tension: np.ndarray | None = None  #: (4,) N
    payload_force_b: np.ndarray | None = None   #: (3,) N, payload axes
    payload_moment_b: np.ndarray | None = None  #: (3,) N m
    buoyancy: float = 0.0        #: N


class Airship(SlingAndGround):
    """One vehicle in MuJoCo with hla_mj's forces.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default: the built-in BQR (:func:`hla_mj.vehicle.definition.load_vehicle`).
    config : {"unloaded", "loaded", "slung", "payload-only", "moored"}
        ``moored``: the unloaded vehicle on its mast (see ``mooring``).
    wind : WindField, optional
        Default: calm air.
    aero : bool
        Hull, tail, payload and parasite aerodynamics on (default True).
    rotors : bool
        Rotor and propeller forces on (default True).
    buoyancy : bool
        Buoyancy on (default True).
    added_mass : bool
        Apparent mass and inertia on (default True).
    ground_contact : bool
        Contact of the ground plane with the container and the vehicle
        (:mod:`hla_mj.vehicle.ground`), for operations near the ground
        (default False: in flight the ground is scenery; always on when moored).
    mooring : MooringDef, optional
        ``moored`` only: the mast and coupling (default: the vehicle folder's
        ``mooring.toml``). Its ballast condition sets the static lift to the
        weight less the heaviness (weigh-off: the mass properties stay the
        vehicle's; see :attr:`static_lift`); with ``lpus = "off"`` the rotor and
        propeller forces are off (their parasite drag stays, it is aerodynamic).
    weak_link : bool
        ``moored`` only: release the coupling when the mast load exceeds the
        weak link's break load (default True; :attr:`break_event` records it).
    kernel : {"native", "reference"}, optional
        Which implementation evaluates the forces (:data:`KERNELS`): the
        compiled kernel or the numpy reference; default :func:`default_kernel`
        ("native" unless set). Same physics (tested to 1e-12 of each load); the
        reference is the one to read, and to step when changing a force model.

    Examples
    --------
    >>> from hla_mj import Airship
    >>> ship = Airship(config="unloaded")
    >>> ship.step(40)              # 1 s (0.025-s steps)
    >>> ship.flight_state()["theta_deg"]  # doctest: +SKIP
    """

    def __init__(self, vehicle: Vehicle | None = None, config: str = "unloaded",
                 wind: WindField | None = None, *, aero: bool = True, rotors: bool = True,
                 buoyancy: bool = True, added_mass: bool = True, ground_contact: bool = False,
                 mooring: MooringDef | None = None, weak_link: bool = True,
                 kernel: str | None = None):
        if kernel is None:
            kernel = default_kernel()
        kernel = _ALIASES.get(kernel, kernel)
        if kernel not in KERNELS:
            raise ValueError(f"kernel: {kernel!r} is not one of {list(KERNELS)}")
        self.vehicle = vehicle if vehicle is not None else load_vehicle()
        self.config = config
        self.mooring = None
        if config == "moored":
            self.mooring = mooring if mooring is not None else load_mooring(self.vehicle)
            if self.mooring.lpus == "off":
                rotors = False
        self.ground_contact = bool(ground_contact) or self.mooring is not None
        spec = build_spec(self.vehicle, config, ground_contact=self.ground_contact,
                          mooring=self.mooring)
        spec.nuserdata = USERDATA_SIZE       # the kernel's outputs (loads), per MjData
        self.model = compile_spec(spec)
        self.data = mujoco.MjData(self.model)
        self._native = None
        self._forces = None
        self._enable = _Switches(self, aero=aero, rotors=rotors, buoyancy=buoyancy,
                                 added_mass=added_mass)
        #: Whether the weak link parts the coupling above its break load.
        self.weak_link = bool(weak_link)
        #: ``None``, or ``{"time_s", "load_N"}`` once the weak link has parted.
        self.break_event: dict | None = None
        #: Whether the LPUs' drive trains are states of the step ([drive_train] enabled).
        self.drive_train = bool(self.vehicle.components["drive_train"].enabled)
        #: Whether the rotors' flapping is a state of the step ([rotor] flapping = "first-order").
        self.flapping_states = bool(self.vehicle.components["rotor"].tpp_dynamics)
        self._check_model()
        self._setup()
        from hla_mj.simulation.kernel import kernel as _k
        from hla_mj.simulation.kernel_packing import NativeForces
        self._forces = NativeForces(self)
        self._native_call = _k.ctypes
        self.loads = self._forces.loads
        if kernel == "native":
            self._native = self._forces
        else:
            self._forces.route_native(False)
        self.set_wind(wind if wind is not None else WindField())
        _SIMS[id(self.data)] = self
        _install()
        if self.drive_train or self.flapping_states:
            _install_act_dyn()
        mujoco.mj_forward(self.model, self.data)
        self.settle_rotor_states()
        self.initial_state = self.get_state()

    @property
    def kernel(self) -> str:
        """The route of the force implementation in use: "native" or "python" (:data:`KERNELS`)."""
        return "python" if self._native is None else "native"

    @property
    def enable(self) -> dict:
        """Effects on/off: "aero", "rotors", "buoyancy", "added_mass" (assignable)."""
        return self._enable

    @property
    def mixer(self):
        """The mixer in use (trim swaps in one without limits to measure saturation)."""
        return self._mixer

    @mixer.setter
    def mixer(self, value) -> None:
        self._mixer = value
        if self._forces is not None:
            self._forces.set_mixer(value)

    @property
    def _sling_attached(self) -> bool:
        return self.__sling

    @_sling_attached.setter
    def _sling_attached(self, value: bool) -> None:
        self.__sling = bool(value)
        if getattr(self, "_forces", None) is not None:
            self._forces.set_enable()

    @property
    def payload_aero(self) -> bool:
        """Payload aerodynamics on (the paper neglects them in its performance trims)."""
        return self._payload_aero

    @payload_aero.setter
    def payload_aero(self, value: bool) -> None:
        self._payload_aero = bool(value)
        if self._forces is not None:
            self._forces.set_enable()

    def use_reference(self, reason: str | None = None) -> None:
        """Switch this vehicle to the Python route (warning once if ``reason`` is given)."""
        if self._native is None:
            return
        if reason is not None:
            warnings.warn(f"hla_mj: the compiled callback cannot evaluate {reason}; this vehicle "
                          f"uses the Python route (the same force models, with {reason} in Python)",
                          RuntimeWarning, stacklevel=3)
        self._forces.route_native(False)
        self._native = None
        if id(self.data) in _SIMS:
            _install()

    # ------------------------------------------------------------------ set-up
    def _check_model(self) -> None:
        m = self.model
        if m.opt.density != 0.0 or m.opt.viscosity != 0.0:
            raise ValueError("MuJoCo's fluid model must stay off (density 0): hla_mj owns aerodynamics")
        if np.any(m.jnt_stiffness) or np.any(m.dof_damping) or np.any(m.tendon_stiffness) \
                or np.any(m.tendon_damping) or np.any(m.dof_armature):
            raise ValueError("the model has MuJoCo passive elements; hla_mj writes qfrc_passive "
                             "itself and would overwrite them")
        if np.any(m.actuator_gainprm) or np.any(m.actuator_biasprm):
            raise ValueError("hla_mj's ctrl channels must be zero-gain actuators")
        names = tuple(m.actuator(i).name for i in range(m.nu))
        if names != CTRL_NAMES + state_actuators(self.vehicle):
            raise ValueError("the model's actuators are not hla_mj's ctrl channels")

    def _setup(self) -> None:
        m, v = self.model, self.vehicle
        comp = v.components
        self.hull_id = m.body("hull").id
        jnt = m.body_jntadr[self.hull_id]
        self.hull_free = bool(m.body_jntnum[self.hull_id] == 1)
        self.hull_dof = int(m.jnt_dofadr[jnt]) if self.hull_free else -1
        self.has_payload_body = "payload" in [m.body(i).name for i in range(m.nbody)]
        self.payload_id = m.body("payload").id if self.has_payload_body else -1
        self.payload_free = self.has_payload_body and m.body_jntnum[self.payload_id] == 1
        self.payload_dof = (int(m.jnt_dofadr[m.body_jntadr[self.payload_id]])
                            if self.payload_free else -1)
        self.rigid_payload = self.has_payload_body and not self.payload_free
        self.cable_ids = np.array([i for i in range(m.ntendon) if m.tendon(i).name.startswith("cable_")],
                                  dtype=int)
        self._sling_attached = self.payload_free
        if self.ground_contact:
            self.ground_geom = m.geom("ground").id
            self.container_geom = m.geom("container").id if self.has_payload_body else -1
            self.container_half_size = np.asarray(m.geom_size[self.container_geom]) if self.has_payload_body \
                else np.zeros(3)

        # Component points in hull axes (paper FRD), from the c.v.
        tail_geo = tail_panel_geometry(comp["tail"])
        pts = [np.zeros(3), *tail_geo["position_b"], *v.lpu.rotor_hub_b, *v.lpu.prop_hub_b]
        groups = ["hull", "tail", "tail"] + ["rotor"] * 4 + ["propeller"] * 4
        if self.rigid_payload:
            pts.append(v.payload.cg_b)
            groups.append("payload")
        self.points_b = np.array(pts)                      # FRD
        self._r_flu = self.points_b * _FLIP                # FLU (MuJoCo hull frame)
        # Points whose rotation-induced velocity each component sees: its own,
        # except the tail panels with the "station" kinematics (TailParams).
        r_vel = self.points_b.copy()
        r_vel[P_TAIL] = tail_geo["velocity_point_b"]
        self._r_vel_flu = r_vel * _FLIP
        self.point_groups = tuple(groups)
        n = len(pts)
        self._rho = v.rho
        # Force-model parameters, looked up once here, never in the step.
        self._hull_p, self._tail_p = comp["hull"], comp["tail"]
        self._rotor_p, self._prop_p = comp["rotor"], comp["propeller"]
        self._payload_p = comp["payload"]
        self._mixer = v.mixer
        self._payload_aero = True
        # The apparent mass about the c.v., paper body axes: every body the hull carries
        # (hla_mj.vehicle.apparent_mass: the hull's own, the tail panels', the rotor discs',
        # a rigid container's). The step carries, by [added_mass] coupling, the full 6 x 6
        # (the coupling of the bodies off the c.v.: the tail's m35 = -m26 = 6,225 slug ft,
        # m24 = 4,568 slug ft, m46 = -4.7e5 slug ft^2) or its diagonal, with its frame and
        # Kirchhoff velocity terms (ApparentMass.in_step).
        am = v.components["apparent_mass"]
        self._AM_step = np.array(am.in_step(self.rigid_payload), dtype=float)
        # the tail plates whose own Kirchhoff couple the lift carries ([added_mass] tail_munk_couple)
        self._tail_plates = am.tail_plates_in_step()
        # a free container's own 6 x 6 about its c.g. in its axes, on its own joint
        self._AM_payload = np.array(am.payload_in_step() if self.payload_free else np.zeros((6, 6)), dtype=float)
        self._am_owns_container = am.owns_container_potential()
        self._buoy = v.displaced_air_weight   # with gravity on the gas body: net = gross lift
        self._drag_area = v.vehicle_drag_area / 4.0
        self._rdir = v.lpu.rotor_direction
        self._pdir = v.lpu.prop_direction
        c, s = math.cos(v.payload.pitch), math.sin(v.payload.pitch)
        self._Rp_rel = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # payload -> hull (FRD)
        self._payload_buoy = v.rho * v.g * float(np.prod(v.payload.size))

        #: The loads of the last evaluation (:class:`ComponentLoads`).
        self.loads = ComponentLoads(v_rel_b=np.zeros((n, 3)), force_b=np.zeros((n, 3)),
                                    moment_b=np.zeros((n, 3)), controls=np.zeros(16),
                                    clipped=np.zeros(16, dtype=np.int8))
        nv = m.nv
        self._M = np.zeros((nv, nv))
        self._A = np.zeros((nv, nv))
        self._R_fixed = None
        # The apparent mass goes into MuJoCo's mass matrix (hla_mj.simulation.apparent_mass).
        self._M_idx = hull_block_index(m, self.hull_dof) if self.hull_free else np.zeros(0, dtype=np.int64)
        self._M_idx_payload = (hull_block_index(m, self.payload_dof) if np.any(self._AM_payload)
                               else np.zeros(0, dtype=np.int64))
        self._M_project = needs_projection(m)
        mujoco.mj_forward(m, self.data)
        if not self.hull_free:
            self._R_fixed = self.data.xmat[self.hull_id].reshape(3, 3).copy()
        # Vehicle (hull subtree) c.g. in hull FLU axes: constant for the rigid tree.
        R = self.data.xmat[self.hull_id].reshape(3, 3)
        self.cg_flu = R.T @ (self.data.subtree_com[self.hull_id] - self.data.xpos[self.hull_id])
        # The mast's coupling (moored): MuJoCo's equality constraint, solved with M + A.
        self._eq_id = -1
        if self.mooring is not None:
            self._eq_id = int(m.equality(MOORING_EQUALITY).id)
            # Weigh-off: the static lift is set to the weight less the heaviness.
            weight = float(m.body_subtreemass[self.hull_id]) * v.g
            self._buoy = weight - self.mooring.heaviness

    def set_wind(self, wind: WindField) -> None:
        """Replace the wind field.

        A wind the compiled callback cannot evaluate (a user's own Python disturbance; see
        :func:`hla_mj.atmosphere.field.representable`) switches this vehicle to the Python
        route, with a warning naming the effect.
        """
        self.wind = wind
        from hla_mj.atmosphere.field import representable
        why = representable(wind)
        if why is not None:
            self.use_reference(why)
        self._forces.set_wind(wind)
        self._hull_wind_eval = None if wind.is_calm else wind.bind(("hull",))

    def _wind_changed(self) -> None:
        """A disturbance of this vehicle's wind was (re-)attached: repack it."""
        if self._forces is not None:
            self.set_wind(self.wind)

    def close(self) -> None:
        """Detach from MuJoCo's callback (the model stays usable without forces)."""
        _SIMS.pop(id(self.data), None)
        if self._forces is not None:
            self._forces.close()
        if _SIMS:
            _install()

    def __del__(self):
        try:
            _SIMS.pop(id(self.data), None)
            if self._forces is not None:
                self._forces.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ use
    def forward(self) -> None:
        """``mj_forward``: recompute all forces and accelerations."""
        if self._forces.wind_stale():
            self.set_wind(self.wind)
        self._forces.check_ready(self.data.time)
        mujoco.mj_forward(self.model, self.data)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps; raise :class:`SimulationDiverged` if it blows up.

        On return the kinematics (positions, orientations) are those of the
        new state, so :meth:`flight_state` reads it directly. A divergence is
        reported with the time it happened and the last finite state (MuJoCo
        resets the state when its accelerations blow up).
        """
        m, d = self.model, self.data
        bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        n_bad = bad.number
        nat = self._forces
        if self._native is not None and _INSTALLED[0] != "native":
            _install()              # Python-route vehicles may have gone since
        if nat.wind_stale():
            self.set_wind(self.wind)
        nat.check_ready(d.time)
        track = bool(nat._turb)
        watch = self._eq_id >= 0 and self.weak_link
        if n > 1 and not track and not watch:
            # MuJoCo steps the batch itself (no Python between the steps); if it diverged,
            # the batch is replayed step by step from its start (deterministic) to report
            # the time it happened, exactly as the loop below does.
            # The physical range (hla_mj.simulation.limits) is checked at the batch's end.
            start = self.get_state()
            t0, dt = d.time, m.opt.timestep
            before = d.warning.number.copy()
            mujoco.mj_step(m, d, nstep=n)
            if bad.number == n_bad and abs(d.time - (t0 + n * dt)) < 0.5 * dt \
                    and not limits.new_mujoco_warnings(d, before) and not limits.out_of_range(self):
                n = 0
            else:
                self.set_state(start)
                n_bad = bad.number
        for _ in range(n):
            t = d.time
            before = d.warning.number.copy()
            mujoco.mj_step(m, d)
            if track:
                nat.after_step()
            # MuJoCo's reset on bad accelerations also clears its warning counts (then
            # counts this one): a count that changed, or a time that went back, tells it
            warned = limits.new_mujoco_warnings(d, before)
            if warned or d.time < t:
                warned = warned or ["state reset"]
                raise SimulationDiverged(f"simulation diverged in the step from t = {t:.3f} s (MuJoCo warning "
                                         f"{', '.join(warned)}; the state may have been reset)", t,
                                         self.flight_state(), {w: (1.0, 0.0) for w in warned})
            if watch and d.eq_active[self._eq_id]:
                load = float(np.linalg.norm(self.mast_force()))
                if load > self.mooring.break_load:
                    self.release_mooring()
                    self.break_event = {"time_s": float(d.time), "load_N": load}
            off = limits.out_of_range(self)
            if off:
                raise SimulationDiverged(f"simulation left its physical range in the step from t = {t:.3f} s: "
                                         f"{limits.describe(off)}", t, self.flight_state(), off)
        mujoco.mj_kinematics(m, d)

    def settle_rotor_states(self) -> None:
        """Put the rotor states in equilibrium at the current state and controls: the
        flapping states ([rotor] flapping = "first-order") at their quasi-static tilts, then
        the drive trains ([drive_train] enabled): each shaft at its set point (the speed
        control point, clipped to its range) and each governor's integrator at the shaft's
        load torque there, so that the engine gives exactly the load's torque (no speed
        error: the proportional part is zero). Called by :meth:`set_flight_state` (so trims
        and operating points carry it) and at construction; nothing without such states.
        Where the load needs more than the engine's torque or power limit there is no such
        equilibrium: the speeds droop from there on."""
        if not (self.drive_train or self.flapping_states):
            return
        m, d = self.model, self.data
        out = self._forces.out
        mujoco.mj_forward(m, d)
        # in this order: the speeds (the set points do not depend on the rest), the tilts at
        # those speeds, the governors at the loads of both
        if self.drive_train:
            d.act[0:8] = out.extra_controls[3:11]      # set points, as applied (clipped)
            mujoco.mj_forward(m, d)
        if self.flapping_states:
            a = int(self._forces.block.tpp_offset)
            d.act[a:a + 8] = out.tpp_quasi_static
            mujoco.mj_forward(m, d)
        if self.drive_train:
            if self.enable["rotors"]:
                d.act[8:12] = out.rotor["torque"]
                d.act[12:16] = out.propeller["torque"]
            else:
                d.act[8:16] = 0.0
            mujoco.mj_forward(m, d)

    def reset(self) -> None:
        """Back to the initial state (time 0), the sling attached."""
        self._sling_attached = self.payload_free
        self.set_state(self.initial_state)
        self.reset_work()
        if self._eq_id >= 0:
            self.break_event = None

    def reset_work(self) -> None:
        """Zero each component's work (``OUTPUT.work``, the ``work_*`` channels): the step
        integrates it from here (:mod:`hla_mj.simulation.work`; the runner calls this at each
        run's start)."""
        from hla_mj.simulation.work import reset_work
        reset_work(self._forces.out)

    # the mast ------------------------------------------------------------------
    @property
    def moored(self) -> bool:
        """Whether the nose coupling is on (``False`` once released or without a mast)."""
        return self._eq_id >= 0 and bool(self.data.eq_active[self._eq_id])

    def release_mooring(self) -> None:
        """Release the nose coupling now (breakaway or unmooring); the ship flies on free.

        Sets ``MjData.eq_active`` off (the model is not rebuilt) and recomputes
        the forces, so no constraint force acts from this instant on.
        """
        if self._eq_id < 0:
            raise ValueError("this configuration has no mast (config='moored' has)")
        self.data.eq_active[self._eq_id] = 0
        mujoco.mj_forward(self.model, self.data)

    def hull_station_loads(self, constraints: bool = True) -> np.ndarray:
        """The hull's running structural loads at the current state (:mod:`hla_mj.forces.hull_stations`):
        one force evaluation (``mj_forward``) with the station loads on.

        Parameters
        ----------
        constraints : bool
            Add the mast's and the ground contacts' part (after MuJoCo's constraint solve:
            :mod:`hla_mj.simulation.constraint_loads`); False: the loads as the force
            evaluation alone gives them.

        Returns
        -------
        ndarray (7, stations, 6)
            Component (``aero``, ``static``, ``inertia``, ``lpu``, ``sling``, ``constraint``, their total) by
            station (nose to tail) by ``(N, V_y, V_z, T, M_y, M_z)``: N and N m, paper body
            axes, the loads on the hull forward of the station about the section centre. A
            view of the outputs (the next evaluation with the station loads on overwrites it).

        Raises
        ------
        ValueError
            The hull has no degree of freedom (``payload-only``).
        """
        if not self.hull_free:
            raise ValueError("hull station loads: the hull is fixed in this configuration")
        st = self._forces.block.hull_stations
        st.on = 1.0
        try:
            mujoco.mj_forward(self.model, self.data)
        finally:
            st.on = 0.0
        if constraints and self.data.nefc:  # the mast's and the ground's part, after the solve
            self.constraint_reader().add_to_station_loads()
        return self._forces.out.hull_stations[:, :int(st.count)]

    def constraint_reader(self):
        """The compiled reader of this ship's constraint forces on the hull
        (:class:`hla_mj.simulation.constraint_loads.ConstraintReader`), made at the first call."""
        if getattr(self, "_constraint_reader", None) is None:
            from hla_mj.simulation.constraint_loads import ConstraintReader
            self._constraint_reader = ConstraintReader(self)
        return self._constraint_reader

    def mast_force(self) -> np.ndarray:
        """The force the ship puts on the masthead, N, world axes (MuJoCo: x north, y west, z up).

        From the last force evaluation: the coupling's constraint force as MuJoCo's
        solver found it with ``M + A`` (``efc_force`` of its rows: the world-frame force
        on the hull's fitting). Zero when released.
        """
        if not self.moored:
            return np.zeros(3)
        d = self.data
        n = d.nefc
        rows = np.flatnonzero((d.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                              & (d.efc_id[:n] == self._eq_id))
        if len(rows) == 0:
            return np.zeros(3)
        return -d.efc_force[rows]

    @property
    def smooth_force(self) -> np.ndarray:
        """Every generalized force but the constraints' of the last evaluation, N / N m
        (``qfrc_passive - qfrc_bias + qfrc_applied`` and ``xfrc_applied``: MuJoCo's
        ``qfrc_smooth``; the apparent mass is in the mass matrix, not in it)."""
        return self.data.qfrc_smooth

    @property
    def static_lift(self) -> float:
        """The buoyant force applied at the c.v., N (moored: weight less heaviness)."""
        return float(self._buoy)

    def _mass_matrix_patched(self) -> bool:
        """Whether ``d.M`` holds the apparent mass the callback last added (bit for bit)."""
        d, out = self.data, self._forces.out
        if not (self._M_idx.size or self._M_idx_payload.size):
            return False
        return ((not self._M_idx.size or np.array_equal(d.M[self._M_idx], out.M_patched))
                and (not self._M_idx_payload.size
                     or np.array_equal(d.M[self._M_idx_payload], out.payload_M_patched)))

    def _update_A(self, R: np.ndarray) -> np.ndarray:
        """The apparent mass in generalized coordinates, (nv, nv): ``J^T M_A J`` in the hull's
        block and a free container's own in its block (hla_mj.simulation.apparent_mass.
        generalized_A, the step's own function)."""
        A = self._A
        if self.hull_free:
            a = self.hull_dof
            A[a:a + 6, a:a + 6] = generalized_A(R, self._AM_step)
        if self._M_idx_payload.size:
            b = self.payload_dof
            A[b:b + 6, b:b + 6] = generalized_A(self.data.xmat[self.payload_id].reshape(3, 3), self._AM_payload)
        return A

    def mechanical_energy(self) -> float:
        """Kinetic energy with the apparent mass plus the potential of weight and static lift, J.

        ``0.5 qvel^T (M + A) qvel + sum m_i g z_i - B z_cv`` (z up, from the ground);
        conserved by the coupling and the Kirchhoff terms when aerodynamics and
        rotors are off.
        """
        m, d = self.model, self.data
        mujoco.mj_fullM(m, d, self._M)      # M + A once the callback has patched it
        MA = self._M
        if (self.enable["added_mass"] and (self.hull_free or self._M_idx_payload.size)
                and not self._mass_matrix_patched()):
            MA = MA + self._update_A(d.xmat[self.hull_id].reshape(3, 3))
        T = 0.5 * d.qvel @ MA @ d.qvel
        V = float(np.sum(m.body_mass * d.xipos[:, 2])) * self.vehicle.g
        if self.enable["buoyancy"]:
            V -= self._buoy * float(d.xpos[self.hull_id][2])
        return float(T + V)

    def get_state(self) -> np.ndarray:
        """Full physics state (MuJoCo ``mjSTATE_FULLPHYSICS`` plus ctrl)."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
        s = np.zeros(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, s, spec)
        return s

    def set_state(self, state: np.ndarray) -> None:
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
        mujoco.mj_setState(self.model, self.data, np.asarray(state, dtype=float), spec)
        mujoco.mj_forward(self.model, self.data)

    # commands and controls -------------------------------------------------
    def set_commands(self, commands_rad: np.ndarray) -> None:
        """The six mixer commands (surge, sway, heave, roll, pitch, yaw), rad."""
        self.data.ctrl[0:6] = commands_rad

    def set_direct_controls(self, controls_rad: np.ndarray) -> None:
        """Direct inputs added to the 16 mixer outputs, rad."""
        self.data.ctrl[6:22] = controls_rad

    def set_gust_inputs(self, hull_b: np.ndarray = (0, 0, 0), tail_b: np.ndarray = (0, 0, 0)) -> None:
        """Uniform gust velocity (body axes, m/s) at the hull (with rotors) and at the tail."""
        self.data.ctrl[22:25] = hull_b
        self.data.ctrl[25:28] = tail_b

    # flight state in the paper's terms --------------------------------------
    def set_flight_state(self, *, u: float = 0.0, v: float = 0.0, w: float = 0.0,
                         p: float = 0.0, q: float = 0.0, r: float = 0.0, phi: float = 0.0,
                         theta: float = 0.0, psi: float = 0.0, altitude_m: float | None = None,
                         place_payload: bool = True) -> None:
        """Set the hull's attitude and the body-axis velocity of the vehicle c.g. (SI).

        With a slung payload it is put at its nominal hanging pose under the
        hull, moving with it, unless ``place_payload`` is False (a payload
        resting on the ground stays where it is).
        """
        from hla_mj.core.frames import quat_mj_from_euler
        d = self.data
        if not self.hull_free:
            raise ValueError("the hull is fixed in this configuration (payload-only)")
        a = self.hull_dof
        qa = self.model.jnt_qposadr[self.model.body_jntadr[self.hull_id]]
        quat = quat_mj_from_euler(phi, theta, psi)
        d.qpos[qa + 3:qa + 7] = quat
        if altitude_m is not None:
            d.qpos[qa + 2] = altitude_m
        Rm = np.zeros(9)
        mujoco.mju_quat2Mat(Rm, quat)
        Rm = Rm.reshape(3, 3)
        w_flu = np.array([p, -q, -r])
        v_cg_flu = np.array([u, -v, -w])
        v_o_flu = v_cg_flu - np.cross(w_flu, self.cg_flu)
        d.qvel[a:a + 3] = Rm @ v_o_flu
        d.qvel[a + 3:a + 6] = w_flu
        if self.payload_free and place_payload:
            self._place_payload_rigidly(Rm, d.qpos[qa:qa + 3].copy(), d.qvel[a:a + 3].copy(), w_flu)
        mujoco.mj_forward(self.model, self.data)
        self.settle_rotor_states()

    def _place_payload_rigidly(self, Rm, x_o, v_o, w_flu) -> None:
        """Put the slung payload at its nominal pose under the hull, moving with it."""
        from hla_mj.vehicle.mjcf import _quat_of_pitch
        m, d = self.model, self.data
        pa = m.jnt_qposadr[m.body_jntadr[self.payload_id]]
        b = self.payload_dof
        r = self.vehicle.payload.cg_b * _FLIP
        d.qpos[pa:pa + 3] = x_o + Rm @ r
        qrel = np.array(_quat_of_pitch(self.vehicle.payload.pitch))
        qh = np.zeros(4)
        mujoco.mju_mat2Quat(qh, Rm.ravel())
        qp = np.zeros(4)
        mujoco.mju_mulQuat(qp, qh, qrel)
        d.qpos[pa + 3:pa + 7] = qp
        d.qvel[b:b + 3] = v_o + Rm @ np.cross(w_flu, r)
        Rrel = np.zeros(9)
        mujoco.mju_quat2Mat(Rrel, qrel)
        d.qvel[b + 3:b + 6] = Rrel.reshape(3, 3).T @ w_flu

    def flight_state(self) -> dict:
        """The vehicle's state in the paper's terms and units (ft, deg, s).

        Velocities are those of the vehicle c.g. (hull with LPUs and, when
        rigid, the payload) in body axes x fwd, y right, z down; alpha and
        beta as the paper defines them, atan(w/u) and atan(v/u), from the
        velocity relative to the air at the c.g.
        """
        d = self.data
        if self.hull_free:
            a = self.hull_dof
            R = d.xmat[self.hull_id].reshape(3, 3)
            v_o, w_flu = d.qvel[a:a + 3], d.qvel[a + 3:a + 6]
        else:
            R, v_o, w_flu = self._R_fixed, np.zeros(3), np.zeros(3)
        v_cg = (v_o @ R + np.cross(w_flu, self.cg_flu)) * _FLIP
        w_b = w_flu * _FLIP
        eul = euler_from_R(S @ R @ S)
        x_cg_w = d.xpos[self.hull_id] + R @ self.cg_flu
        air = v_cg - self._wind_body(R, x_cg_w)
        vn = R @ (v_cg * _FLIP) * _FLIP  # NED velocity of the c.g.
        ft = 1.0 / units.FT
        deg = 1.0 / units.DEG
        return {
            "t_s": float(d.time),
            "u_ft_s": float(v_cg[0] * ft), "v_ft_s": float(v_cg[1] * ft), "w_ft_s": float(v_cg[2] * ft),
            "p_deg_s": float(w_b[0] * deg), "q_deg_s": float(w_b[1] * deg), "r_deg_s": float(w_b[2] * deg),
            "phi_deg": float(eul[0] * deg), "theta_deg": float(eul[1] * deg), "psi_deg": float(eul[2] * deg),
            "h_ft": float(x_cg_w[2] * ft), "hdot_ft_s": float(-vn[2] * ft),
            "airspeed_ft_s": float(np.linalg.norm(air)) * ft,
            "alpha_deg": math.degrees(math.atan2(air[2], air[0])) if air[0] or air[2] else 0.0,
            "beta_deg": math.degrees(math.atan2(air[1], air[0])) if air[0] or air[1] else 0.0,
        }

    def _wind_body(self, R: np.ndarray, x_w: np.ndarray) -> np.ndarray:
        if self._hull_wind_eval is None:
            return np.zeros(3)
        w_e = self._hull_wind_eval(self.data.time, (x_w * _FLIP)[None, :])[0]
        return ((w_e * _FLIP) @ R) * _FLIP

    # mass properties from the compiled model --------------------------------
    def apparent_mass_matrix(self) -> np.ndarray:
        """The apparent mass the hull's free joint carries in MuJoCo's mass matrix: 6 x 6
        about the c.v., paper body axes (u v w p q r), SI; zero with the hull fixed or the
        effect off. Every body's total, or its diagonal with ``[added_mass] coupling =
        "diagonal"``."""
        if not (self.hull_free and self.enable["added_mass"]):
            return np.zeros((6, 6))
        return self._AM_step.copy()

    def mass_properties(self) -> dict:
        """Mass, c.g. and inertia of the vehicle (hull subtree) from the MuJoCo model.

        Returns SI values in the paper's body axes from the hull c.v.
        """
        m, d = self.model, self.data
        R = d.xmat[self.hull_id].reshape(3, 3)
        bodies = [i for i in range(m.nbody) if self._in_hull_tree(i)]
        mass = float(sum(m.body_mass[i] for i in bodies))
        com_w = d.subtree_com[self.hull_id]
        I = np.zeros((3, 3))
        for i in bodies:
            Ri = d.ximat[i].reshape(3, 3)
            Ii = Ri @ np.diag(m.body_inertia[i]) @ Ri.T
            rr = d.xipos[i] - com_w
            I += Ii + m.body_mass[i] * (rr @ rr * np.eye(3) - np.outer(rr, rr))
        I_b = S @ (R.T @ I @ R) @ S
        return {"mass": mass, "cg_b": self.cg_flu * _FLIP, "inertia_b": I_b}

    def _in_hull_tree(self, i: int) -> bool:
        m = self.model
        while i > 0:
            if i == self.hull_id:
                return True
            i = m.body_parentid[i]
        return False
