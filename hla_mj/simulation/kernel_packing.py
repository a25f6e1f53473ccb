"""The Python side of the compiled kernel (:mod:`hla_mj.simulation.kernel`): the
``mjData`` field offsets, the parameter block packed from an Airship, what it can
represent of a wind field, and the views of the outputs the recorder reads
(:class:`NativeForces`)."""
from __future__ import annotations

import ctypes
import functools
import os
import re

import mujoco
import numpy as np

from hla_mj.core.compiled import new_record, to_record
from hla_mj.simulation.kernel_layout import (
    DATA_FIELDS,
    MAX_CABLES,
    MAX_NV,
    MAX_POINTS,
    OUTPUT,
    SCRATCH,
    USERDATA_SIZE,
    VEHICLE,
)
from hla_mj.simulation.kernel_native import register, set_userdata_offset, unregister

__all__ = ["data_offsets", "representable", "pack_block", "NativeForces"]

#: Bytes of the mjData struct scanned for its pointer fields.
_SCAN_BYTES = 1 << 20


def _struct_words(address: int, nbytes: int) -> np.ndarray:
    return np.frombuffer((ctypes.c_int64 * (nbytes // 8)).from_address(address), dtype=np.int64)


def data_offsets(model: mujoco.MjModel, data: mujoco.MjData) -> dict:
    """Byte offsets in the ``mjData`` struct of the fields the kernel reads.

    The pointer fields of ``mjData`` follow one another in the order MuJoCo's shipped
    header ``mjdata.h`` declares them. The struct's position of that run is found from
    ``qvel``: each 8-byte word of the struct holding the address of the bindings'
    ``data.qvel`` array is a candidate, and the one for which every field the kernel
    reads holds exactly its bindings' array address (``data.xmat.ctypes.data``, ...)
    is taken. ``time`` is found by a probe value written and restored.

    Returns
    -------
    dict
        Field name (:data:`~hla_mj.simulation.kernel_layout.DATA_FIELDS`) -> byte offset
        (-1 for a field of zero size, which the kernel skips).

    Raises
    ------
    RuntimeError
        No consistent layout was found.
    """
    order = _header_order()
    base = data._address
    pointers = [f for f in DATA_FIELDS if f != "time"]
    needed = {"qvel", "xmat", "xpos", "ctrl", "qfrc_passive", "M", "userdata", "qfrc_bias"}
    if model.ntendon:
        needed |= {"ten_length", "ten_velocity", "ten_J"}
    if model.na:
        needed |= {"act"}
    targets = {f: getattr(data, f).ctypes.data for f in needed}
    # Read the struct forward in small chunks and stop at the first consistent layout: never
    # past it (mjData is a few hundred kB, often a mapping of its own: reading beyond its end
    # faults). A chunk that holds qvel's pointer ends inside the pointer run that follows it.
    qi = order.index("qvel")
    chunk = 256
    out = None
    pos = 0
    while out is None:
        if pos >= _SCAN_BYTES:
            raise RuntimeError("mjData: no struct layout consistent with mjdata.h found")
        words = _struct_words(base + pos, chunk)
        for h in np.flatnonzero(words == targets["qvel"]):
            run0 = pos + int(h) * 8 - 8 * qi
            if run0 < 0:
                continue
            offs = {f: run0 + 8 * order.index(f) for f in needed}
            if all(_struct_words(base + o, 8)[0] == targets[f] for f, o in offs.items()):
                out = {f: offs.get(f, -1) for f in pointers}
                break
        pos += chunk
    # time: a double field; find it by a probe value
    saved = data.time
    probe = 1234.5678910111213
    data.time = probe
    pw = np.frombuffer(np.float64(probe).tobytes(), dtype=np.int64)[0]
    hits = np.flatnonzero(_struct_words(base, out["qvel"]) == pw)
    data.time = saved
    if hits.size != 1:
        raise RuntimeError(f"mjData.time: found {hits.size} times in the struct")
    out["time"] = int(hits[0]) * 8
    return out


@functools.lru_cache(maxsize=1)
def _header_order() -> list:
    """Pointer fields of ``mjData`` in declaration order, read from MuJoCo's shipped header."""
    path = os.path.join(os.path.dirname(mujoco.__file__), "include", "mujoco", "mjdata.h")
    with open(path) as fh:
        text = fh.read()
    body = text[text.index("struct mjData_"):]
    return re.findall(r"^\s*\w+\*\s+(\w+);", body, flags=re.M)


def representable(wind) -> str | None:
    """None if the compiled step can evaluate ``wind``; else the name of the effect it cannot."""
    from hla_mj.atmosphere.field import representable as _r
    return _r(wind)


def pack_block(ship):
    """Every parameter of ``ship`` (an :class:`hla_mj.simulation.airship.Airship`) in a new
    :data:`~hla_mj.simulation.kernel_layout.VEHICLE` record, by name.

    The force models' records are built from their parameter objects
    (:func:`hla_mj.core.compiled.to_record`); the wind is written separately
    (:func:`hla_mj.atmosphere.field.pack_wind`).
    """
    m, d, v = ship.model, ship.data, ship.vehicle
    if m.nv > MAX_NV:
        raise ValueError(f"the model has {m.nv} degrees of freedom; the compiled step handles {MAX_NV}")
    B = new_record(VEHICLE)
    for f, off in data_offsets(m, d).items():
        B.data_offset[f] = off
    set_userdata_offset(int(B.data_offset["userdata"]))
    B.nv, B.nbody, B.ntendon, B.nM = m.nv, m.nbody, m.ntendon, m.nC
    B.hull_id, B.hull_free, B.hull_dof = ship.hull_id, ship.hull_free, ship.hull_dof
    B.payload_id, B.payload_free, B.payload_dof = ship.payload_id, ship.payload_free, ship.payload_dof
    B.rigid_payload = ship.rigid_payload
    if ship.hull_free:
        B.M_index[:] = ship._M_idx
    B.M_project = ship._M_project
    n = len(ship.points_b)
    if n > MAX_POINTS - 1:
        raise ValueError(f"{n} component points; the compiled step handles {MAX_POINTS - 1}")
    B.n_points = n
    B.r_flu[:n] = ship._r_flu
    B.r_vel_flu[:n] = ship._r_vel_flu
    from hla_mj.atmosphere.wind import GROUPS
    B.point_group[:n] = [GROUPS.index(g) for g in ship.point_groups]
    B.point_group[12] = GROUPS.index("payload")          # the slung payload's c.g.
    if ship._R_fixed is not None:
        B.R_fixed[:] = ship._R_fixed
    B.added_mass[:] = ship._AM_step
    B.tail_plate_mass[:], B.tail_plate_normal[:], B.tail_plate_point[:], on = ship._tail_plates
    B.tail_plate_couple_removed = 1.0 if on else 0.0
    B.payload_added_mass_on = ship._M_idx_payload.size > 0 and ship.payload_free
    if B.payload_added_mass_on:
        B.payload_added_mass[:] = ship._AM_payload
        B.payload_M_index[:] = ship._M_idx_payload
    B.rotor_direction[:] = ship._rdir
    B.propeller_direction[:] = ship._pdir
    B.R_payload_hull[:] = ship._Rp_rel
    B.rho, B.static_lift, B.payload_static_lift = ship._rho, ship._buoy, ship._payload_buoy
    B.lpu_drag_area = ship._drag_area
    ids = list(ship.cable_ids)
    if len(ids) > MAX_CABLES:
        raise ValueError(f"{len(ids)} sling cables; the compiled step handles {MAX_CABLES}")
    B.n_cables = len(ids)
    if ids:
        sl = v.payload.sling
        B.cable_id[:len(ids)] = ids
        B.cable_rest_length[:len(ids)] = np.broadcast_to(sl.rest_length, len(ids))
        B.cable_stiffness[:len(ids)] = np.broadcast_to(sl.stiffness, len(ids))
        B.cable_damping[:len(ids)] = np.broadcast_to(sl.damping, len(ids))
    from hla_mj.forces.hull import HULL
    from hla_mj.forces.payload import PAYLOAD
    from hla_mj.forces.propeller import PROPELLER
    from hla_mj.forces.rotor import ROTOR
    from hla_mj.forces.tail import TAIL
    to_record(ship._hull_p, HULL, B.hull)
    to_record(ship._tail_p, TAIL, B.tail)
    to_record(ship._rotor_p, ROTOR, B.rotor)
    to_record(ship._prop_p, PROPELLER, B.propeller)
    to_record(ship._payload_p, PAYLOAD, B.payload)
    if ship.hull_free:
        from hla_mj.forces.hull_stations import HULL_STATIONS
        to_record(hull_stations_params(ship), HULL_STATIONS, B.hull_stations)
    if ship._am_owns_container:
        # its potential flow is the vehicle's: in B.added_mass (rigid) or B.payload_added_mass
        B.payload.added_mass_diag[:] = 0.0
    set_mixer(B, ship.mixer)
    set_enable(B, ship)
    set_interference(B, ship)
    set_drive_train(B, ship)
    B.timestep = m.opt.timestep
    B.rk4_stages = 1.0 if m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 else 0.0
    return B


def set_drive_train(B, ship) -> None:
    """The drive trains ([drive_train]; hla_mj.forces.drive_train): the speed range always;
    the model's activations: the drive train's states when enabled, then the rotors'
    flapping states ([rotor] flapping = "first-order"), on the actuators after the ctrl
    channels (hla_mj.vehicle.mjcf.state_actuators)."""
    from hla_mj.forces.drive_train import DRIVE_TRAIN, N_STATES
    from hla_mj.simulation.kernel_layout import N_CTRL
    from hla_mj.vehicle.mjcf import state_actuators
    p = ship.vehicle.components["drive_train"]
    to_record(p, DRIVE_TRAIN, B.drive_train)
    m = ship.model
    want = len(state_actuators(ship.vehicle))
    if m.na != want or (want and (m.nu != N_CTRL + want or m.actuator_actadr[N_CTRL] != 0)):
        raise ValueError(f"the model has {m.na} activation states; the vehicle's drive train and "
                         f"flapping need {want} on the actuators after the ctrl channels")
    B.n_act = want
    B.tpp_offset = N_STATES if p.enabled else 0


def _pose_in(m, b: int, root: int):
    """Body ``b``'s frame in body ``root``'s (rotation, position), composed along the tree."""
    chain = []
    while b != root:
        chain.append(b)
        b = int(m.body_parentid[b])
    R, p = np.eye(3), np.zeros(3)
    for c in reversed(chain):
        Rc = np.zeros(9)
        mujoco.mju_quat2Mat(Rc, m.body_quat[c])
        p = p + R @ m.body_pos[c]
        R = R @ Rc.reshape(3, 3)
    return R, p


def hull_stations_params(ship, count: int = 21):
    """The hull's stations and structure (:class:`~hla_mj.forces.hull_stations.HullStationsParams`)
    from the model: every body of the hull's free joint (its mass, c.g. and inertia in hull
    axes), the hull structure spread as its shell, the lifting gas as its volume, the others
    at their c.g.; the sling's hull attachments; the hull's block of ``mjData.M``."""
    from hla_mj.forces.hull_stations import POINT, SHELL, VOLUME, HullStationsParams
    from hla_mj.simulation.apparent_mass import hull_block_index
    m = ship.model
    h = ship.hull_id
    flip = np.array([1.0, -1.0, -1.0])
    shapes = {"hull": SHELL, "lifting_gas": VOLUME}
    bodies = []
    for b in range(m.nbody):
        if int(m.body_weldid[b]) != h or m.body_mass[b] <= 0.0:
            continue
        R, p = _pose_in(m, b, h)
        Ri = np.zeros(9)
        mujoco.mju_quat2Mat(Ri, m.body_iquat[b])
        Ri = R @ Ri.reshape(3, 3)
        I = Ri @ np.diag(m.body_inertia[b]) @ Ri.T
        cg = p + R @ m.body_ipos[b]
        bodies.append((float(m.body_mass[b]), cg * flip, I * np.outer(flip, flip),
                       shapes.get(m.body(b).name, POINT)))
    sites = []
    if ship.payload_free:
        for c in ship.vehicle.payload.sling.names:
            sid = m.site(f"hull_{c}").id
            R, p = _pose_in(m, int(m.site_bodyid[sid]), h)
            sites.append((p + R @ m.site_pos[sid]) * flip)
    hp = ship._hull_p
    pairs = [(i, j) for i in range(6) for j in range(i + 1)]
    pay = {}
    if ship.payload_free:
        p = ship.payload_id
        pay = dict(payload_M_index=hull_block_index(m, ship.payload_dof, pairs, missing=-1),
                   payload_mass=float(m.body_mass[p]), payload_cg=np.array(m.body_ipos[p]))
    return HullStationsParams.build(length=hp.length, diameter=hp.diameter, exponent=hp.profile_exponent,
                                    bodies=bodies, cable_site=sites, gravity=np.array(m.opt.gravity),
                                    M_index=hull_block_index(m, ship.hull_dof, pairs), count=count, **pay)


def set_interference(B, ship) -> None:
    """The interference models' switches and set-up ([interference]; hla_mj.forces.interference):
    the hull's potential flow at the tail panels' a.c. and the rotor and propeller hubs
    (points 1 to 10; the hull's own point and a rigid payload's see none); the rotor wakes'
    download elements (the hull's top, C_d its cross-flow eta C_dc; each LPU's nacelle and
    strut, hla_mj.forces.rotor_wake.LPU_PLAN); the wakes at the container (a switch)."""
    v = ship.vehicle
    itf = v.components.get("interference")
    B.hull_flow_on = 0.0
    B.hull_flow_G[:] = 0.0
    B.rotor_wake_on = 0.0
    B.container_wake_on = 0.0
    if itf is None:
        return
    B.container_wake_on = 1.0 if itf.container_wake else 0.0
    if itf.hull_flow:
        from hla_mj.forces.hull_flow import hull_flow_of_profile, influence_matrices
        flow = hull_flow_of_profile(v.hull_length, v.hull_diameter, v.hull_profile_exponent)
        n = min(len(ship.points_b), 11)
        B.hull_flow_G[1:n] = influence_matrices(flow, ship.points_b[1:n])
        B.hull_flow_on = 1.0
    if itf.rotor_wake:
        from hla_mj.forces import rotor_wake as rw
        hp = ship._hull_p
        X, Y, Z, A = rw.hull_top_elements(v.hull_length, v.hull_diameter, v.hull_profile_exponent)
        cda = [A * hp.crossflow_drag_coefficient * hp.crossflow_efficiency]
        parts = [(X, Y, Z)]
        for i in range(4):
            x, y, z, a = rw.lpu_plan_elements(v, i)
            parts.append((x, y, z))
            cda.append(a * rw.LPU_PLAN["cd"])
        rw.wake_elements(*(np.concatenate([p_[k] for p_ in parts]) for k in range(3)),
                         np.concatenate(cda), out=B.wake)
        B.rotor_wake_on = 1.0


def set_mixer(B, mixer) -> None:
    """Write the mixer (matrix and limits) into the block."""
    from hla_mj.forces.mixer import MIXER
    to_record(mixer, MIXER, B.mixer)


def set_enable(B, ship) -> None:
    """Write the on/off switches into the block."""
    en = ship.enable
    B.aero_on = bool(en["aero"])
    B.rotors_on = bool(en["rotors"])
    B.buoyancy_on = bool(en["buoyancy"])
    B.added_mass_on = bool(en["added_mass"])
    B.payload_aero_on = bool(ship.payload_aero)
    B.sling_attached = bool(ship._sling_attached)


class _KernelLoads:
    """:class:`hla_mj.simulation.airship.ComponentLoads` read from the outputs in
    ``mjData.userdata`` (the :data:`~hla_mj.simulation.kernel_layout.OUTPUT` record).

    The arrays are views of what the last evaluation wrote (``clipped`` is
    converted to int8 on reading); copy them to keep a value.
    """

    def __init__(self, ship, out):
        from hla_mj.forces.propeller import PropellerLoads
        from hla_mj.forces.rotor import RotorLoads
        n = len(ship.points_b)
        self._ship = ship
        self._out = out
        self.v_rel_b = out.v_rel_b[:n]
        self.force_b = out.force_b[:n]
        self.moment_b = out.moment_b[:n]
        self.controls = out.controls
        #: (11,) the other control points as applied: fin commands (rad), speeds above rated (rad/s)
        self.extra_controls = out.extra_controls
        self._rotor = RotorLoads(**{f: out.rotor[f] for f in RotorLoads._fields})
        self._prop = PropellerLoads(**{f: out.propeller[f] for f in PropellerLoads._fields})
        self._cable = out.cable_tension[:len(ship.cable_ids)]
        self._pf = out.payload_force_b
        self._pm = out.payload_moment_b

    @property
    def clipped(self) -> np.ndarray:
        return self._out.clipped.astype(np.int8)

    @property
    def rotor(self):
        return self._rotor if self._ship.enable["rotors"] else None

    @property
    def propeller(self):
        return self._prop if self._ship.enable["rotors"] else None

    @property
    def cable_tension(self):
        return self._cable if self._ship.payload_free else None

    @property
    def _payload_on(self) -> bool:
        s = self._ship
        return s.payload_free and s.enable["aero"] and s.payload_aero

    @property
    def payload_force_b(self):
        return self._pf if self._payload_on else None

    @property
    def payload_moment_b(self):
        return self._pm if self._payload_on else None

    @property
    def buoyancy(self) -> float:
        return float(self._out.buoyancy)


def outputs(data) -> np.record:
    """The :data:`~hla_mj.simulation.kernel_layout.OUTPUT` record of an ``MjData``'s
    userdata (a view: what the last evaluation wrote)."""
    return data.userdata[:USERDATA_SIZE].view(OUTPUT).view(np.recarray)[0]


class NativeForces:
    """One vehicle's link to the compiled step: its block, routing entry, outputs and wind.

    Parameters
    ----------
    ship : hla_mj.simulation.airship.Airship
        Built with ``model.nuserdata >= USERDATA_SIZE``.
    """

    #: Grid rows of turbulence kept generated ahead of the farthest row asked for.
    GRID_MARGIN = 4096

    def __init__(self, ship):
        m, d = ship.model, ship.data
        if m.nuserdata < USERDATA_SIZE:
            raise ValueError(f"the model reserves {m.nuserdata} userdata; the kernel needs "
                             f"{USERDATA_SIZE}")
        if d.ten_J.size != m.ntendon * m.nv:
            raise ValueError("the kernel reads a dense tendon Jacobian")
        self.ship = ship
        self.block = pack_block(ship)
        self._keep: list = []
        self._turb: list = []
        self._python: list = []
        self.userdata = d.userdata
        self.out = outputs(d)
        self.loads = _KernelLoads(ship, self.out)
        self._scratch = new_record(SCRATCH)
        self._address = m._address
        self._registered = False
        self.route_native(True)

    def route_native(self, on: bool) -> None:
        """Route MuJoCo's compiled callback to this vehicle (or not: the Python route)."""
        if on and not self._registered:
            register(self._address, self.block)
        elif not on and self._registered:
            unregister(self._address)
        self._registered = on

    def close(self) -> None:
        self.route_native(False)

    def set_mixer(self, mixer) -> None:
        set_mixer(self.block, mixer)

    def set_enable(self) -> None:
        set_enable(self.block, self.ship)

    def set_wind(self, wind) -> None:
        """Write ``wind``: its compiled disturbances into the block; any others (a user's
        own Python disturbance, the Python route only) are evaluated in Python each step."""
        from hla_mj.atmosphere.field import pack_wind
        from hla_mj.atmosphere.turbulence import DrydenTurbulence
        from hla_mj.atmosphere.wind import WindField
        compiled = [dd for dd in wind.disturbances if callable(getattr(dd, "pack", None))]
        self._python = [dd for dd in wind.disturbances if dd not in compiled]
        self._turb = [(k, dist) for k, dist in enumerate(compiled) if isinstance(dist, DrydenTurbulence)]
        self._wind = wind
        self._packed = WindField(wind.steady_e, compiled)
        self._anchors = [_attachment(dist) for dist in wind.disturbances]
        self.out.wind_report[:] = 0.0
        for _, dist in self._turb:
            if dist.anchor is not None:
                self._ensure_grid(dist, self.GRID_MARGIN)
        self._keep = pack_wind(self._packed, self.block.wind)
        self._extra = None
        if self._python:
            self._extra = WindField((0.0, 0.0, 0.0), self._python)
            groups = self.ship.point_groups + ("payload",)
            self._extra_eval = self._extra.bind(groups)
        self.block.extra_wind_on = 1.0 if self._python else 0.0

    def _ensure_grid(self, dist, rows: int) -> bool:
        if dist._grid.shape[0] < rows:
            dist._extend(rows)
            return True
        return False

    def check_ready(self, t: float) -> None:
        """Raise the model's error for a disturbance that is not ready (not attached)."""
        for dist in self._wind.disturbances:
            if not _ready(dist):
                dist(t, np.zeros((1, 3)))

    def wind_stale(self) -> bool:
        """True if a disturbance was re-attached or its field regenerated since packing."""
        w = self._wind
        return any(_attachment(dist) is not a for dist, a in zip(w.disturbances, self._anchors))

    def after_step(self) -> None:
        """Keep the turbulence fields generated ahead of the vehicle; raise on a miss."""
        rep = self.out.wind_report
        if rep[0] != 0.0:
            st = int(rep[0])
            rep[0] = 0.0
            from hla_mj.core.validation import ParameterError
            raise ParameterError("turbulence field asked for before its start" if st == 2 else
                                 "turbulence field asked for beyond the rows generated ahead "
                                 "(raise NativeForces.GRID_MARGIN)")
        grew = False
        for k, dist in self._turb:
            dr = self.block.wind.disturbances[k]
            need = int(rep[1 + k]) + self.GRID_MARGIN
            if need > dr["rows"] or dist._grid.ctypes.data != dr["grid"]:
                self._ensure_grid(dist, need)
                grew = True
        if grew:
            from hla_mj.atmosphere.field import pack_wind
            self._keep = pack_wind(self._packed, self.block.wind)

    # ------------------------------------------------------------------ the Python route
    def evaluate(self, m, d) -> None:
        """The Python route's ``mjcb_control``: the compiled :func:`~hla_mj.simulation.kernel.evaluate`
        called from Python (plain Python under ``NUMBA_DISABLE_JIT=1``), after a user's own
        Python disturbances were evaluated at the points."""
        from hla_mj.simulation.kernel import evaluate, points_ned, record_ud_M_patched
        B, S = self.block, self._scratch
        ship = self.ship
        if self._extra is not None:
            R = d.xmat[ship.hull_id].reshape(3, 3) if ship.hull_free else ship._R_fixed
            x = d.xpos[ship.hull_id]
            pts = np.zeros((MAX_POINTS, 3))
            points_ned(B, np.ascontiguousarray(R), x[0], x[1], x[2], pts)
            n = B.n_points
            if ship.payload_free:
                pts[12] = d.xpos[ship.payload_id] * (1.0, -1.0, -1.0)
            sel = list(range(n)) + [12]
            B.extra_wind_e[sel] = self._extra_eval(d.time, pts[sel])
        nt = m.ntendon
        if evaluate(B, self.out, S, d.qvel, d.xmat, d.xpos, d.ctrl, d.time, d.qfrc_passive,
                    d.ten_length, d.ten_velocity, d.ten_J.reshape(nt, m.nv), d.M, d.qfrc_bias,
                    d.act):
            mujoco.mj_factorM(m, d)
            if B.M_project:
                mujoco.mj_projectConstraint(m, d)
            record_ud_M_patched(B, self.out, d.M)


def _ready(dist) -> bool:
    """False for a disturbance that cannot be evaluated yet (not attached)."""
    ready = getattr(dist, "ready", None)
    return True if ready is None else bool(ready())


def _attachment(dist):
    """What attaching ``dist`` sets (a gust's anchor, a wind shift's steady wind): a new
    object after each attach, so :meth:`NativeForces.wind_stale` sees a re-attach."""
    from hla_mj.atmosphere.wind_shift import WindShift
    if isinstance(dist, WindShift):
        return dist.base_e
    return getattr(dist, "anchor", None)
