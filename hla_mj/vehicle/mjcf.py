"""Build the MuJoCo model of a vehicle from its definition (MuJoCo's mjSpec).

The vehicle folder (``models/bqr/``) holds the MJCF skeleton: the bodies,
sites, tendons and their names, and a ``scene.xml`` adding the environment.
:func:`build_spec` loads it as an :class:`mujoco.MjSpec` and writes every
physical number into it from the :class:`~hla_mj.vehicle.definition.Vehicle` (masses,
inertias, positions, sizes), so that a changed parameter changes the model;
then it shapes the configuration:

``unloaded``
    hull and four LPUs (125,000 lb), no payload.
``loaded``
    the payload rigidly attached to the hull at its nominal hanging pose
    (165,000 lb), no cables.
``slung``
    the payload as a free body on four cables (spatial tendons).
``payload-only``
    the hull fixed in the world (held in steady flight; the flight speed
    comes from the wind), the payload on its cables (the paper's Table 2,
    line d).
``moored``
    the unloaded vehicle on its mast (:mod:`hla_mj.vehicle.mooring`): a world
    body ``mast`` with a visible column and the ``masthead`` site, a hull site
    ``mooring_fitting``, and the nose coupling as an equality constraint
    ``mooring`` (a ball: ``connect`` between the two sites) that can be
    released at run time (``MjData.eq_active``) without rebuilding; the ground
    plane takes contacts with the hull, LPU and tail geoms
    (:func:`hla_mj.vehicle.ground.enable_ground_contact`, always on when moored).

It also adds the ``ctrl`` channels read by the callbacks: the six mixer
commands, the 16 direct controls and six gust inputs (see :data:`CTRL_NAMES`).
They are zero-gain actuators: MuJoCo applies no force for them; hla_mj's
callbacks read ``data.ctrl``, so ``mjd_transitionFD`` gives their columns.
"""
from __future__ import annotations

import contextlib
import re
from pathlib import Path

import mujoco
import numpy as np

from hla_mj.core.frames import S, flip_yz
from hla_mj.core.geometry import hull_radius
from hla_mj.core.validation import ParameterError
from hla_mj.forces.drive_train import STATE_NAMES
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES, FIN_CONTROL_NAMES, SPEED_CONTROL_NAMES
from hla_mj.forces.rotor import TPP_STATE_NAMES
from hla_mj.vehicle.definition import CONFIGURATIONS, Vehicle

__all__ = ["CTRL_NAMES", "DRIVE_TRAIN_ACTUATORS", "TPP_ACTUATORS", "state_actuators", "GUST_NAMES", "EXTRA_CTRL", "build_spec", "build_model", "compile_spec", "callbacks_detached", "mjcf_path", "scene_path",
           "hull_mesh", "tail_panel_mesh", "INITIAL_ALTITUDE_M", "add_mast", "MOORING_EQUALITY"]

#: Name of the nose coupling's equality constraint in the moored model.
MOORING_EQUALITY = "mooring"
#: The coupling's constraint reference (time constant s, damping ratio): MuJoCo's
#: default; with the coupling nearly hard (MOORING_SOLIMP) it sets only how fast a
#: drift off the masthead is pulled back (roots near -50 1/s).
MOORING_SOLREF = (0.02, 1.0)
#: The coupling's impedance: MuJoCo's largest (0.9999) at every distance, so that the
#: constraint (solved by MuJoCo with the apparent mass in its mass matrix,
#: hla_mj.simulation.apparent_mass) is nearly hard: it gives way to ~1e-4 of the
#: acceleration a hard one stops (a ship placed exactly on the masthead carries that
#: much less than the static load until the fitting settles, within the time constant),
#: and the moored roots are those of a hard coupling to < 1e-5 of their size. A constant
#: impedance also keeps the finite-difference linearization free of the default solimp's
#: |r|-dependence (1e-4 in the roots).
MOORING_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: The constraint solver's tolerance in the moored model (MuJoCo's default 1e-8). MuJoCo
#: scales its Newton solver's cost and gradient by the model's mean inertia, which for a
#: 125,000 lb ship makes 1e-8 stop at the warm start on about every other step: the
#: mast load then jitters by 6e-6 of itself (0.1 N in 15 kN, still air, 30 ft/s). 1e-12
#: takes one Newton iteration every time (the coupling alone is a quadratic problem) and
#: keeps the load steady to 2e-10.
MOORING_SOLVER_TOLERANCE = 1e-12

#: Gust input channels, m/s, body axes (x fwd, y right, z down) at the hull
#: (hull, rotors and propellers) and at the tail panels.
GUST_NAMES = ("gust_hull_u", "gust_hull_v", "gust_hull_w", "gust_tail_u", "gust_tail_v", "gust_tail_w")
#: All ``ctrl`` channels in order: commands (rad), direct controls (rad), gusts (m/s), then
#: the paper's other control points (issue 27): fin commands (rad) and each LPU's rotor and
#: propeller speed above rated (rad/s), 0 by default (:data:`EXTRA_CTRL`).
CTRL_NAMES = (tuple(f"cmd_{c}" for c in COMMANDS) + tuple(f"ctl_{c}" for c in CONTROL_NAMES) + GUST_NAMES
              + tuple(f"ctl_{c}" for c in FIN_CONTROL_NAMES + SPEED_CONTROL_NAMES))
#: The drive train's state actuators ([drive_train] enabled), after the ctrl channels: one
#: per state of hla_mj.forces.drive_train.STATE_NAMES, its activation the state.
DRIVE_TRAIN_ACTUATORS = tuple(f"state_{n}" for n in STATE_NAMES)
#: The rotors' flapping-state actuators ([rotor] flapping = "first-order"), after those.
TPP_ACTUATORS = tuple(f"state_{n}" for n in TPP_STATE_NAMES)


def state_actuators(vehicle: Vehicle) -> tuple:
    """The names of the vehicle's state actuators (after the ctrl channels): the drive
    train's ([drive_train] enabled), then the rotors' flapping ([rotor] flapping =
    "first-order"); their activations are the states (named without ``state_``)."""
    c = vehicle.components
    return ((DRIVE_TRAIN_ACTUATORS if c["drive_train"].enabled else ())
            + (TPP_ACTUATORS if c["rotor"].tpp_dynamics else ()))

#: The ``ctrl`` index of the first fin command (then rudder, aileron, the four rotor speeds,
#: the four propeller speeds).
EXTRA_CTRL = 28

#: Height of the hull c.v. above the ground plane at start, m (1000 ft).
INITIAL_ALTITUDE_M = 304.8

_INTEGRATORS = {"RK4": mujoco.mjtIntegrator.mjINT_RK4, "Euler": mujoco.mjtIntegrator.mjINT_EULER}


def mjcf_path(vehicle: Vehicle) -> Path:
    """The vehicle's MJCF skeleton file: ``[vehicle] mjcf`` beside the vehicle file,
    else the package's (``models/bqr/bqr.xml``; every number in it comes from the
    vehicle file anyway)."""
    return _skeleton_file(vehicle, "mjcf", "bqr.xml")


def scene_path(vehicle: Vehicle) -> Path:
    """The vehicle's scene (environment around the vehicle file), else the package's."""
    return _skeleton_file(vehicle, "scene", "scene.xml")


def _skeleton_file(vehicle: Vehicle, key: str, default: str) -> Path:
    """The file ``[vehicle] <key>`` names: beside the vehicle file, else the built-in
    model's file of that name (the loader checked one of them exists)."""
    name = str(vehicle.toml.get("vehicle", {}).get(key, default))
    p = vehicle.path.parent / name
    if p.is_file():
        return p
    from hla_mj.vehicle.definition import default_vehicle_path
    return default_vehicle_path().parent / name


_INCLUDE = re.compile(r"""<include\s+file\s*=\s*(["'])(.*?)\1\s*/>""")


def _read_spec(vehicle: Vehicle, scene: bool) -> mujoco.MjSpec:
    """The MjSpec of the vehicle's skeleton (``[vehicle] mjcf``), in its scene if asked.

    The scene includes one skeleton; if that is not the file ``[vehicle] mjcf`` names
    (the built-in scene with an own skeleton), the scene's include is pointed at it, so
    the model is always built from the skeleton the vehicle file names."""
    skel = mjcf_path(vehicle).resolve()
    src = scene_path(vehicle).resolve() if scene else skel
    key = "scene" if scene else "mjcf"
    try:
        if not scene:
            return mujoco.MjSpec.from_file(str(src))
        text = src.read_text()
        inc = _INCLUDE.findall(text)
        if len(inc) != 1:
            raise ParameterError(f"vehicle.scene: {src} must include exactly one skeleton (<include file=.../>), "
                                 f"found {len(inc)}")
        if (src.parent / inc[0][1]).resolve() == skel:
            return mujoco.MjSpec.from_file(str(src))
        text = _INCLUDE.sub(lambda m: f'<include file="{skel}"/>', text)
        return mujoco.MjSpec.from_string(text)
    except ValueError as e:   # MuJoCo's XML parser: a missing or broken skeleton / scene
        if isinstance(e, ParameterError):
            raise
        raise ParameterError(f"vehicle.{key}: MuJoCo cannot read {src}" + ("" if not scene else f" with {skel}")
                             + f": {str(e).strip().splitlines()[0] if str(e).strip() else e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError(f"vehicle.{key}: cannot read {src} ({e})") from None


def _flu(v_frd: np.ndarray) -> list:
    return flip_yz(np.asarray(v_frd, dtype=float)).tolist()


def _quat_of_pitch(theta: float) -> list:
    """MuJoCo quaternion of a body pitched by theta (paper sign: nose up +)."""
    c, s = np.cos(theta), np.sin(theta)
    R_frd = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, (S @ R_frd @ S).ravel())
    return q.tolist()


def build_spec(vehicle: Vehicle, config: str = "unloaded", *, scene: bool = True,
               altitude_m: float = INITIAL_ALTITUDE_M, ground_contact: bool = False,
               mooring=None) -> mujoco.MjSpec:
    """The vehicle's MjSpec for a configuration, every number from ``vehicle``.

    Parameters
    ----------
    vehicle : Vehicle
    config : {"unloaded", "loaded", "slung", "payload-only"}
    scene : bool
        Include the environment (ground, sky, light) of ``scene.xml``.
    altitude_m : float
        Initial height of the hull c.v. above the ground, m (``moored``: set by
        the mast, the fitting at the masthead with the hull level).
    ground_contact : bool
        Contact between the ground plane and the container and vehicle
        (:func:`hla_mj.vehicle.ground.enable_ground_contact`); off in flight,
        always on when ``moored``.
    mooring : MooringDef, optional
        ``moored`` only; default the vehicle folder's (:func:`~hla_mj.vehicle.mooring.load_mooring`).
    """
    if config not in CONFIGURATIONS:
        raise ParameterError(f"config: {config!r} is not one of {list(CONFIGURATIONS)}")
    spec = _read_spec(vehicle, scene)
    spec.modelname = f"{vehicle.name} ({config})"
    if config == "moored":
        if mooring is None:
            from hla_mj.vehicle.mooring import load_mooring
            mooring = load_mooring(vehicle)
        altitude_m = mooring.mast_height - float(flip_yz(mooring.fitting_b)[2])

    opt = spec.option
    opt.timestep = vehicle.timestep
    opt.integrator = _INTEGRATORS[vehicle.integrator]
    opt.gravity = [0.0, 0.0, -vehicle.g]
    opt.density = 0.0      # MuJoCo's fluid model stays off: hla_mj owns aerodynamics
    opt.viscosity = 0.0

    try:
        _set_hull(spec, vehicle, altitude_m)
        _set_lpus(spec, vehicle)
        _set_payload(spec, vehicle, altitude_m)
    except AttributeError as e:      # spec.body/site/geom(name) is None: a skeleton without it
        raise ParameterError(f"vehicle.mjcf: {mjcf_path(vehicle)} is not an airship skeleton (an element the "
                             f"model sets is missing: {e}); start from the built-in model's bqr.xml") from None

    if config in ("unloaded", "moored"):
        _delete_cables(spec)
        spec.delete(spec.body("payload"))
    elif config == "loaded":
        _delete_cables(spec)
        spec.delete(spec.body("payload"))
        _add_payload_body(spec, spec.body("hull"), vehicle, rigid=True, altitude_m=altitude_m)
    elif config == "payload-only":
        spec.delete(spec.joint("hull_free"))
    if config == "moored":
        add_mast(spec, vehicle, mooring)
        ground_contact = True          # a ship that drops its tail touches the ground

    if ground_contact:
        if not scene:
            raise ParameterError("ground_contact needs the scene (its ground plane)")
        from hla_mj.vehicle.ground import enable_ground_contact
        enable_ground_contact(spec, vehicle)      # with its own step, [ground] timestep_s
    _add_ctrl_channels(spec, state_actuators(vehicle))
    return spec


def build_model(vehicle: Vehicle, config: str = "unloaded", **kw) -> mujoco.MjModel:
    """Compile :func:`build_spec` into an :class:`mujoco.MjModel`."""
    return compile_spec(build_spec(vehicle, config, **kw))


@contextlib.contextmanager
def callbacks_detached():
    """MuJoCo's control and activation-dynamics callbacks detached inside the block (and
    restored after): for models that are not hla_mj vehicles, compiled or run forward while
    vehicles (and their callbacks) live."""
    prev, prev_act = mujoco.get_mjcb_control(), mujoco.get_mjcb_act_dyn()
    mujoco.set_mjcb_control(None)
    mujoco.set_mjcb_act_dyn(None)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(prev)
        mujoco.set_mjcb_act_dyn(prev_act)


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile with MuJoCo's control callback detached.

    Compilation runs MuJoCo's forward dynamics on bare, temporary data; the
    Python callback hla_mj installs for its simulators must not see it.
    """
    with callbacks_detached():
        return spec.compile()


def _set_hull(spec: mujoco.MjSpec, v: Vehicle, altitude_m: float) -> None:
    hull = spec.body("hull")
    hull.pos = [0.0, 0.0, altitude_m]
    hull.explicitinertial = True
    hull.mass = v.hull_mass
    hull.ipos = _flu(v.hull_cg_b)
    hull.iquat = [1.0, 0.0, 0.0, 0.0]
    hull.inertia = v.hull_inertia.tolist()
    # never MuJoCo's simple (diagonal-block) body: the apparent mass is written into the
    # hull's whole mass-matrix block (hla_mj.simulation.apparent_mass)
    hull.simple = 0
    verts, faces = hull_mesh(v)
    spec.add_mesh(name="hull_envelope", uservert=verts.ravel().tolist(), userface=faces.ravel().tolist())
    env = spec.geom("envelope")                 # drawn only: the hull's forces are hla_mj's
    env.type = mujoco.mjtGeom.mjGEOM_MESH
    env.meshname = "hull_envelope"
    gas = spec.body("lifting_gas")
    gas.explicitinertial = True
    gas.mass = v.gas_mass
    gas.ipos = [0.0, 0.0, 0.0]
    a, b = 0.5 * v.hull_length, 0.5 * v.hull_diameter
    gas.inertia = [v.gas_mass * 0.4 * b * b, v.gas_mass * (a * a + b * b) / 5.0,
                   v.gas_mass * (a * a + b * b) / 5.0]      # uniform spheroid of gas
    spec.site("hull_nose").pos = [0.5 * v.hull_length, 0.0, 0.0]
    tail = v.components["tail"]
    from hla_mj.forces.tail import tail_panel_geometry
    geo = tail_panel_geometry(tail)
    for i, side in enumerate(("right", "left")):
        spec.site(f"tail_{side}").pos = _flu(geo["position_b"][i])
        pv, pf = tail_panel_mesh(v, geo, i)
        spec.add_mesh(name=f"tail_{side}_plate", uservert=pv.ravel().tolist(), userface=pf.ravel().tolist())
        panel = spec.geom(f"tail_{side}_panel")      # drawn only: the tail's forces are hla_mj's
        panel.type = mujoco.mjtGeom.mjGEOM_MESH
        panel.meshname = f"tail_{side}_plate"
        panel.pos, panel.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
        panel.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT     # the skeleton's euler= no longer applies
    for name, pos in zip(("fore_left", "fore_right", "aft_left", "aft_right"),
                         v.payload.sling.hull_points_b):
        spec.site(f"hull_{name}").pos = _flu(pos)


def hull_mesh(v: Vehicle, n_stations: int = 72, n_around: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """The envelope as a closed triangle mesh of its meridian profile (MuJoCo body frame).

    Rings of ``n_around`` vertices at ``n_stations`` stations between the tips, spaced
    as the cosine of a uniform angle (dense at the blunt nose and stern), radius from
    :func:`hla_mj.core.geometry.hull_radius`; one vertex at each tip. Faces wind
    counter-clockwise seen from outside.

    Returns
    -------
    verts : ndarray (n_stations * n_around + 2, 3)
        m, x forward from the c.v., y left, z up.
    faces : ndarray (2 * n_around * n_stations, 3)
        Vertex indices.
    """
    L, D, n = v.hull_length, v.hull_diameter, v.hull_profile_exponent
    s = 0.5 * L * (1.0 - np.cos(np.linspace(0.0, np.pi, n_stations + 2)[1:-1]))     # from the nose
    r = hull_radius(s, L, D, n)
    a = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    ring = np.stack([np.repeat(0.5 * L - s, n_around), np.outer(r, np.cos(a)).ravel(),
                     np.outer(r, np.sin(a)).ravel()], axis=1)
    verts = np.vstack([ring, [[0.5 * L, 0.0, 0.0], [-0.5 * L, 0.0, 0.0]]])
    nose, tail = len(ring), len(ring) + 1
    j = np.arange(n_around)
    jn = (j + 1) % n_around
    faces = [np.stack([np.full(n_around, nose), j, jn], axis=1)]
    for k in range(n_stations - 1):
        a0, b0 = k * n_around + j, k * n_around + jn
        a1, b1 = a0 + n_around, b0 + n_around
        faces += [np.stack([a0, a1, b0], axis=1), np.stack([b0, a1, b1], axis=1)]
    last = (n_stations - 1) * n_around
    faces.append(np.stack([np.full(n_around, tail), last + jn, last + j], axis=1))
    return verts.astype(float), np.vstack(faces).astype(int)


def tail_panel_mesh(v: Vehicle, geo: dict, i: int, n_chord: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Tail panel ``i`` as a thin plate whose root follows the hull surface (body frame).

    The plate lies in the panel's plane (the body x axis and its span direction), its
    chord from a quarter chord ahead of the a.c. to three quarters aft; the root edge is
    on the hull's meridian profile at each chord station, the tip a straight edge one
    span outboard of the hull radius at the a.c. station. Thickness 3 % of the chord.

    Returns
    -------
    verts : ndarray (4 n_chord, 3), faces : ndarray (8 (n_chord - 1) + 4, 3)
        m in the MuJoCo body frame (x forward, y left, z up); faces wound outward.
    """
    L, D, n = v.hull_length, v.hull_diameter, v.hull_profile_exponent
    span, chord = float(geo["span"]), float(geo["chord"])
    x_ac = float(geo["position_b"][i][0])
    xs = np.linspace(x_ac + 0.25 * chord, x_ac - 0.75 * chord, n_chord)
    d = np.asarray(geo["span_direction_b"][i], dtype=float)
    d = np.array([0.0, d[1], d[2]]) / max(float(np.linalg.norm(d[1:])), 1e-9)
    nrm = np.cross([1.0, 0.0, 0.0], d)
    r_root = hull_radius(np.clip(0.5 * L - xs, 0.0, L), L, D, n)
    r_tip = float(hull_radius(0.5 * L - x_ac, L, D, n)) + span
    h = 0.015 * chord * nrm
    ex = np.array([1.0, 0.0, 0.0])
    pts = []
    for x, r0 in zip(xs, r_root):
        root, tip = x * ex + r0 * d, x * ex + r_tip * d
        pts += [root + h, root - h, tip + h, tip - h]      # 0 root top, 1 root bottom, 2 tip top, 3 tip bottom
    verts = flip_yz(np.array(pts))
    quads = []
    for k in range(n_chord - 1):
        a, b = 4 * k, 4 * (k + 1)
        quads += [(a + 0, a + 2, b + 2, b + 0), (a + 1, b + 1, b + 3, a + 3),
                  (a + 0, b + 0, b + 1, a + 1), (a + 2, a + 3, b + 3, b + 2)]
    last = 4 * (n_chord - 1)
    quads += [(0, 1, 3, 2), (last, last + 2, last + 3, last + 1)]
    centre = verts.mean(axis=0)
    faces = []
    for q in quads:
        for tri in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
            p0, p1, p2 = verts[list(tri)]
            if np.dot(np.cross(p1 - p0, p2 - p0), (p0 + p1 + p2) / 3.0 - centre) < 0.0:
                tri = (tri[0], tri[2], tri[1])
            faces.append(tri)
    return verts, np.array(faces, dtype=int)


def _set_lpus(spec: mujoco.MjSpec, v: Vehicle) -> None:
    lp = v.lpu
    rotor_r = 0.5 * v.components["rotor"].diameter
    prop_r = 0.5 * v.components["propeller"].diameter
    for i in range(4):
        n = f"lpu{i + 1}"
        b = spec.body(n)
        b.pos = _flu(lp.cg_b[i])
        b.explicitinertial = True
        b.mass = lp.mass
        b.ipos = [0.0, 0.0, 0.0]
        b.inertia = [lp.inertia] * 3
        rh = _flu(lp.rotor_hub_b[i] - lp.cg_b[i])
        ph = _flu(lp.prop_hub_b[i] - lp.cg_b[i])
        spec.site(f"{n}_rotor_hub").pos = rh
        spec.site(f"{n}_prop_hub").pos = ph
        spec.geom(f"{n}_rotor_disc").pos = rh
        spec.geom(f"{n}_rotor_disc").size = [rotor_r, 0.03, 0.0]
        spec.geom(f"{n}_rotor_blade").pos = [rh[0], rh[1], rh[2] + 0.05]
        spec.geom(f"{n}_rotor_blade").size = [rotor_r, 0.03 * rotor_r, 0.04]
        spec.geom(f"{n}_prop_disc").pos = ph
        spec.geom(f"{n}_prop_disc").size = [prop_r, 0.03, 0.0]
        spec.geom(f"{n}_mast").fromto = [0.0, 0.0, 0.0, *rh]
        # Outrigger to the hull surface at the LPU's station and height.
        x_b, y_b, z_b = lp.cg_b[i]
        s_nose = 0.5 * v.hull_length - x_b
        r_hull = float(hull_radius(s_nose, v.hull_length, v.hull_diameter, v.hull_profile_exponent))
        half_w = np.sqrt(max(r_hull ** 2 - z_b ** 2, 0.0))
        inward = -np.sign(y_b) * max(abs(y_b) - half_w, 0.5)
        spec.geom(f"{n}_outrigger").fromto = [0.0, 0.0, 0.0, *_flu([0.0, inward, 0.0])]


def _set_payload(spec: mujoco.MjSpec, v: Vehicle, altitude_m: float) -> None:
    p = v.payload
    b = spec.body("payload")
    cg = np.asarray(_flu(p.cg_b))
    b.pos = [cg[0], cg[1], altitude_m + cg[2]]
    b.quat = _quat_of_pitch(p.pitch)
    # its whole mass-matrix block stored: the free container's apparent mass is written
    # into it (hla_mj.simulation.apparent_mass)
    b.simple = 0
    _fill_payload(spec, b, v)


def _fill_payload(spec: mujoco.MjSpec, b, v: Vehicle) -> None:
    p = v.payload
    b.explicitinertial = True
    b.mass = p.mass
    b.ipos = [0.0, 0.0, 0.0]
    b.inertia = p.inertia.tolist()
    spec.geom("container").size = (0.5 * p.size).tolist()
    for name, pos in zip(("fore_left", "fore_right", "aft_left", "aft_right"), p.sling.payload_points_p):
        spec.site(f"payload_{name}").pos = _flu(pos)


def _add_payload_body(spec: mujoco.MjSpec, parent, v: Vehicle, rigid: bool, altitude_m: float) -> None:
    p = v.payload
    b = parent.add_body(name="payload", pos=_flu(p.cg_b), quat=_quat_of_pitch(p.pitch))
    b.add_geom(name="container", type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.5 * p.size).tolist(),
               rgba=[0.85, 0.45, 0.1, 1.0], contype=0, conaffinity=0, group=1)
    b.add_site(name="payload_cg", pos=[0.0, 0.0, 0.0], group=4)
    for name in ("fore_left", "fore_right", "aft_left", "aft_right"):
        b.add_site(name=f"payload_{name}", group=4)
    _fill_payload(spec, b, v)


def _delete_cables(spec: mujoco.MjSpec) -> None:
    for t in list(spec.tendons):
        if t.name.startswith("cable_"):
            spec.delete(t)


def add_mast(spec: mujoco.MjSpec, vehicle: Vehicle, mooring) -> None:
    """Put the mast in the world and couple the hull's nose fitting to it.

    The masthead is at world ``(0, 0, mast_height)``; the hull (already in the
    spec) is moved so that its fitting sits there with the hull level, heading
    north. Adds the world body ``mast`` (column geom, visual only: contype 0,
    so a ship pitched nose down passes through it; the ground is what the
    tail and LPUs touch), the site ``masthead``, the hull site
    ``mooring_fitting`` and the equality :data:`MOORING_EQUALITY` (``connect``
    between the two sites: a ball joint at the masthead, free in yaw, pitch
    and roll; active at start).
    """
    h = float(mooring.mast_height)
    fit = np.asarray(flip_yz(mooring.fitting_b), dtype=float)
    spec.body("hull").pos = [-fit[0], -fit[1], h - fit[2]]
    spec.body("hull").add_site(name="mooring_fitting", pos=fit.tolist(), size=[0.6, 0, 0],
                               rgba=[0.9, 0.2, 0.1, 1.0], group=4)
    mast = spec.worldbody.add_body(name="mast", pos=[0.0, 0.0, 0.0])
    r = 0.5 * float(mooring.mast_diameter)
    mast.add_geom(name="mast_column", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  fromto=[0.0, 0.0, 0.0, 0.0, 0.0, h - 2.0 * r], size=[r, 0.0, 0.0],
                  rgba=[0.55, 0.3, 0.2, 1.0], contype=0, conaffinity=0, group=1)
    mast.add_geom(name="mast_head", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[0.0, 0.0, h - r],
                  size=[1.2 * r, 0.0, 0.0], rgba=[0.3, 0.3, 0.3, 1.0], contype=0, conaffinity=0, group=1)
    mast.add_site(name="masthead", pos=[0.0, 0.0, h], size=[0.6, 0, 0], group=4)
    eq = spec.add_equality(name=MOORING_EQUALITY, type=mujoco.mjtEq.mjEQ_CONNECT,
                           objtype=mujoco.mjtObj.mjOBJ_SITE, name1="mooring_fitting", name2="masthead")
    eq.active = True
    eq.solref = list(MOORING_SOLREF)
    eq.solimp = list(MOORING_SOLIMP)
    spec.option.tolerance = MOORING_SOLVER_TOLERANCE


def _add_ctrl_channels(spec: mujoco.MjSpec, states: tuple = ()) -> None:
    # The channels carry inputs, never a force (zero gain). They sit on a joint (the hull's
    # free joint, the payload's in "payload-only"): a joint transmission costs MuJoCo
    # nothing per step, where a site transmission computes a site Jacobian per channel
    # (bare step 18.5 -> 13.8 us, trajectories bitwise the same; issue 18).
    names = [j.name for j in spec.joints]
    target = "hull_free" if "hull_free" in names else "payload_free"
    # the drive train's and the flapping states (state_actuators) are the activations of
    # zero-gain actuators with user dynamics after the ctrl channels (their ctrl is unused):
    # MuJoCo integrates them with the rest of the state (RK4 too), mjd_transitionFD
    # differences them, and their rates come from the step (hla_mj.simulation.kernel.act_dyn)
    for name in CTRL_NAMES + states:
        a = spec.add_actuator(name=name, target=target)
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        if name in states:
            a.dyntype = mujoco.mjtDyn.mjDYN_USER
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.biastype = mujoco.mjtBias.mjBIAS_NONE
        a.gainprm = [0.0] * 10
        a.biasprm = [0.0] * 10
        a.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
