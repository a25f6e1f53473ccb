"""Closed-loop analysis: the linear plant with the flight control system's linear
controller interconnected (``control.interconnect``), closed-loop roots named after the
open-loop modes they move from, payload-mode matching, and the one-call analysis behind
``hla-mj modes --closed-loop``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from hla_mj.control.controller_file import CHANNELS, CTRL_INDEX, MEASUREMENTS, REFERENCES, FCSParams
from hla_mj.control.fcs import NM, FlightControlSystem, _Geometry, _measure, controller_matrices
from hla_mj.core.units import FT as _FT

__all__ = ["schedule_note", "sensor_jacobian", "LinearPlant", "linear_plant", "closed_loop_matrix", "ClosedLoop", "root_table", "pendulum_fraction", "match_payload_modes", "closed_loop_system", "closed_loop_modes", "ClosedLoopAnalysis", "closed_loop_analysis"]


# ----------------------------------------------------------------------------- closed loop
def schedule_note(params: FCSParams, airspeed: float) -> str | None:
    """A sentence when ``airspeed`` (m/s) lies beyond the schedule's ends (gains held), else None."""
    bp = np.asarray(params.airspeed, dtype=float)
    if airspeed > bp[-1] + 1e-9:
        return (f"airspeed {airspeed / _FT:.1f} ft/s is beyond the schedule's last breakpoint "
                f"{bp[-1] / _FT:g} ft/s: the gains are held at their {bp[-1] / _FT:g} ft/s values")
    if airspeed < bp[0] - 1e-9:
        return (f"airspeed {airspeed / _FT:.1f} ft/s is below the schedule's first breakpoint "
                f"{bp[0] / _FT:g} ft/s: the gains are held at their {bp[0] / _FT:g} ft/s values")
    return None



def sensor_jacobian(fcs: FlightControlSystem, ship, eps: float = 1e-6) -> np.ndarray:
    """``dm/d(dq, qvel)`` (13 x 2nv) of the sensors at the ship's state, centred differences.

    MuJoCo tangent coordinates (``mj_integratePos`` for the rotations), as
    :func:`hla_mj.analysis.linearize.continuous_jacobians`.
    """
    from hla_mj.analysis.linearize import tangent_jacobian
    g = _Geometry(ship, fcs.params)
    buf = np.zeros(NM)
    angles = np.zeros(NM, dtype=bool)
    angles[0:3] = True
    return tangent_jacobian(ship.model, ship.data, lambda q, v: _measure(g, q, v, buf).copy(),
                            angles, eps)


@dataclass
class LinearPlant:
    """The open-loop plant as the controller sees it (SI, paper states).

    Attributes
    ----------
    A : ndarray (n, n)
    B : ndarray (n, 12)
        Inputs :attr:`inputs`: the six mixer commands (rad) and the six gusts (m/s).
    C : ndarray (13, n)
        Sensor values (:data:`MEASUREMENTS`) per state.
    states : tuple of str
        All paper states of the configuration (hull position included).
    inputs : tuple of str
    model : LinearModel
        From :func:`hla_mj.analysis.linearize.linearize`.
    psi0, airspeed : float
        Trim heading (rad) and measured airspeed (m/s) for the controller.
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    states: tuple
    inputs: tuple
    model: Any
    psi0: float
    airspeed: float

    @property
    def sling_drop(self) -> float:
        """Sling drop of the linear model, m (0 without a slung payload): the arm
        :func:`pendulum_fraction` turns relative attitude into motion with."""
        return float(getattr(self.model, "payload_ref_length", 0.0) or 0.0)

    def select(self, position_hold: bool, altitude_hold: bool = False
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
        """``A, B, C, states`` without the hull position (exact) unless position hold is on
        (with altitude hold only, the altitude ``h`` is kept)."""
        drop = () if position_hold else ("x", "y") if altitude_hold else ("x", "y", "h")
        keep = [i for i, n in enumerate(self.states) if n not in drop]
        return (self.A[np.ix_(keep, keep)], self.B[keep], self.C[:, keep],
                tuple(self.states[i] for i in keep))


def linear_plant(operating_point, ship, fcs: FlightControlSystem, eps: float = 1e-6) -> LinearPlant:
    """Linearize the plant with the controller's sensors at an operating point."""
    from hla_mj.analysis.linearize import linearize, state_map_jacobian
    lm = linearize(operating_point, ship, states="all", inputs=("commands", "gusts"), eps=eps)
    G = lm.tangent[2] if getattr(lm, "tangent", None) is not None else state_map_jacobian(ship)
    Sj = sensor_jacobian(fcs, ship, eps)
    # the rotor states (MuJoCo activations: drive trains, flapping) reach no sensor
    Sj = np.hstack([Sj, np.zeros((Sj.shape[0], G.shape[1] - Sj.shape[1]))])
    Cm = Sj @ np.linalg.inv(G)
    inputs = tuple(lm.inputs)
    B = lm.B_full[:, [CTRL_INDEX[n] for n in inputs]]
    psi0, va = fcs._trim_heading_airspeed(ship)
    return LinearPlant(lm.A_full.copy(), B, Cm, tuple(lm.all_states), inputs, lm, psi0, va)


def closed_loop_matrix(plant: LinearPlant, s: Mapping[str, np.ndarray], enabled=None,
                       position_hold: bool = False, full: bool = False, altitude_hold: bool = False):
    """Closed-loop system matrix by direct algebra (fast; for design loops).

    The same system as :func:`closed_loop_system` builds with
    ``control.interconnect`` (tested): states the plant's (position dropped
    unless ``position_hold``; ``h`` kept with ``altitude_hold``) then the six integrators.

    Returns
    -------
    A : ndarray (n, n)
    states : tuple of str
    B_ref, C_meas : ndarray (n, 9), (13, n)
        Only with ``full``: the reference inputs (:data:`REFERENCES`, SI) and
        the sensor outputs (:data:`MEASUREMENTS`).
    """
    A, B, C, st = plant.select(position_hold, altitude_hold)
    Ak, Bk, Ck, Dk = controller_matrices(s, enabled, position_hold, plant.psi0, altitude_hold)
    Bc = B[:, :6]
    Dm, Bm = Dk[:, :NM], Bk[:, :NM]
    top = np.hstack([A + Bc @ Dm @ C, Bc @ Ck])
    bot = np.hstack([Bm @ C, Ak])
    Acl = np.vstack([top, bot])
    names = st + tuple(f"i_{c}" for c in CHANNELS)
    if not full:
        return Acl, names
    Br = np.vstack([Bc @ Dk[:, NM:NM + 9], Bk[:, NM:NM + 9]])
    Cm = np.hstack([C, np.zeros((NM, 6))])
    return Acl, names, Br, Cm


@dataclass
class ClosedLoop:
    """A closed-loop linear model and its roots.

    Attributes
    ----------
    sys : control.StateSpace
        States: the plant's paper states (SI; without the hull position
        x, y, h unless position hold is on) then the integrators
        ``i_<channel>`` (rad). Inputs: ``ref_<name>`` (9, SI), ``pilot_<channel>``
        (6, rad), ``gust_*`` (6, m/s). Outputs: the plant states, the
        commands ``cmd_<channel>`` (rad) and the measurements ``m_<name>``.
    poles : ndarray
        Closed-loop eigenvalues, 1/s (sorted by real part, largest first).
    roots : list of dict
        :func:`root_table` of the poles (paper notation).
    open_loop_poles : ndarray
        The plant's eigenvalues over the same plant states, 1/s.
    plant : LinearPlant
    controller : control.StateSpace
    pendulum, open_loop_pendulum : ndarray
        :func:`pendulum_fraction` of each pole (NaN without a slung payload).
    states : tuple of str
        State names of ``sys`` (plant states, then ``i_<channel>``).
    payload_modes : list of (complex, complex or None)
        Each open-loop payload mode (pendulum, yaw, bounce of the slung
        load) and its closed-loop counterpart (:func:`match_payload_modes`).
    is_payload : ndarray of bool
        Closed-loop poles that are counterparts of payload modes (both
        roots of a pair); the others are the vehicle's (hull) modes.
    """
    sys: Any
    poles: np.ndarray
    roots: list
    open_loop_poles: np.ndarray
    plant: Any
    controller: Any
    pendulum: np.ndarray
    open_loop_pendulum: np.ndarray
    states: tuple
    payload_modes: list = field(default_factory=list)
    is_payload: np.ndarray | None = None

    def __iter__(self):
        return iter((self.sys, self.roots))

    @property
    def stable(self) -> bool:
        """All closed-loop roots in the left half plane."""
        return bool(np.all(self.poles.real < 0.0))


def root_table(poles: np.ndarray, tol: float = 1e-9) -> list[dict]:
    """Roots in the paper's notation (Table 2): ``1/T`` or ``[zeta, omega]``.

    Parameters
    ----------
    poles : array of complex, 1/s

    Returns
    -------
    list of dict
        Real roots ``{"kind": "real", "one_over_T_1_s": -s, "real_1_s": s}``
        (positive ``1/T`` is stable, as the paper's parentheses), each
        complex pair once ``{"kind": "oscillatory", "zeta_nd", "omega_rad_s",
        "real_1_s", "imag_rad_s"}``; ordered by real part, largest first.
    """
    out = []
    for s in sorted(np.asarray(poles, dtype=complex), key=lambda z: (-z.real, -z.imag)):
        if abs(s.imag) <= tol * max(1.0, abs(s)):
            out.append({"kind": "real", "one_over_T_1_s": float(-s.real), "real_1_s": float(s.real)})
        elif s.imag > 0:
            w = abs(s)
            out.append({"kind": "oscillatory", "zeta_nd": float(-s.real / w), "omega_rad_s": float(w),
                        "real_1_s": float(s.real), "imag_rad_s": float(s.imag)})
    return out


def pendulum_fraction(A: np.ndarray, states: Sequence[str], eig=None, *,
                      arm_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and the share of payload motion relative to the hull in each mode.

    For each eigenvector: ``|r| / (|r| + |v_cg| / |lambda|)`` with ``r`` the
    payload's motion relative to the hull: its c.g. position relative to the
    hull c.v. (hull axes, m; states ``x_p y_p z_p``) and, with ``arm_m``, its
    attitude relative to the hull's (``phi_p - phi`` ...) times ``arm_m``,
    ``|r|^2 = |r_p|^2 + arm_m^2 |d att|^2`` (so the payload's yaw vibration,
    a rotation on the cables with little c.g. motion, counts as payload
    motion); ``v_cg / lambda`` the hull c.g. displacement (m). Near 1: the
    payload swings, bounces or twists on its cables while the hull barely
    moves (the payload modes of Table 2 line e); near 0: payload and hull
    move together (vehicle modes). NaN without a slung payload. State names
    may carry a subsystem prefix (``plant_x_p``).

    Parameters
    ----------
    A : ndarray (n, n)
    states : sequence of str
    eig : (eigenvalues, eigenvectors), optional
        ``np.linalg.eig(A)`` if already computed.
    arm_m : float
        Length that turns relative attitude (rad) into motion (m); the sling
        drop (``LinearModel.payload_ref_length``) is natural. 0: c.g. only.

    Returns
    -------
    eigenvalues : ndarray (n,)
    fraction : ndarray (n,)
    """
    lam, V = np.linalg.eig(A) if eig is None else eig
    st = [n.split("_", 1)[1] if n.startswith(("plant_", "fcs_")) else n for n in states]
    if "x_p" not in st:
        return lam, np.full(len(lam), np.nan)
    ip = [st.index(s) for s in ("x_p", "y_p", "z_p")]
    ih = [st.index(s) for s in ("u", "v", "w")]
    rp = np.linalg.norm(V[ip, :], axis=0)
    if arm_m > 0.0:
        ia = [st.index(s) for s in ("phi_p", "theta_p", "psi_p")]
        ja = [st.index(s) for s in ("phi", "theta", "psi")]
        rp = np.sqrt(rp ** 2 + (arm_m * np.linalg.norm(V[ia, :] - V[ja, :], axis=0)) ** 2)
    dh = np.linalg.norm(V[ih, :], axis=0) / np.maximum(np.abs(lam), 1e-9)
    return lam, rp / np.maximum(rp + dh, 1e-300)


def match_payload_modes(open_loop: np.ndarray, open_fraction: np.ndarray, closed_loop: np.ndarray,
                        closed_fraction: np.ndarray, threshold: float = 0.5) -> list[tuple[int, int]]:
    """Closed-loop counterparts of the open loop's payload modes.

    The open loop's payload modes are its oscillatory roots with a
    :func:`pendulum_fraction` of at least ``threshold`` (the payload swings
    or bounces on the cables, Table 2 line e); each is matched, in order of
    frequency, to the nearest unused oscillatory closed-loop root whose
    fraction is at least ``0.6 threshold``.

    Returns
    -------
    list of (int, int)
        Index into ``open_loop`` and into ``closed_loop`` (-1: none found).
    """
    ol = np.asarray(open_loop)
    cl = np.asarray(closed_loop)
    ko = [k for k in np.flatnonzero((open_fraction >= threshold) & (ol.imag > 1e-6))]
    ko.sort(key=lambda k: abs(ol[k]))
    free = set(np.flatnonzero((closed_fraction >= 0.6 * threshold) & (cl.imag > 1e-6)).tolist())
    out = []
    for k in ko:
        if not free:
            out.append((int(k), -1))
            continue
        i = min(free, key=lambda i: abs(cl[i] - ol[k]))
        free.discard(i)
        out.append((int(k), int(i)))
    return out


def closed_loop_system(operating_point, ship, fcs: FlightControlSystem | None = None, *,
                       position_hold: bool | None = None, plant: LinearPlant | None = None,
                       eps: float = 1e-6) -> ClosedLoop:
    """The closed-loop linear model at an operating point, integrator states included.

    The plant is :func:`hla_mj.analysis.linearize.linearize` (paper states, SI) with
    the mixer commands and the gusts as inputs; the sensors are the
    controller's own sensor functions, differenced in MuJoCo's tangent space
    and mapped to the paper's states with the linearization's change of
    coordinates; the controller is :meth:`FlightControlSystem.linear_controller`;
    ``control.interconnect`` closes the loops (commands and measurements
    connected by name). Without position hold the hull position (x, y, h)
    is dropped (nothing depends on it: exact); with altitude hold ``h`` is kept.

    Parameters
    ----------
    operating_point : OperatingPoint
        A trim of ``ship`` (applied to it).
    ship : Airship
    fcs : FlightControlSystem, optional
        Default: the controller file beside the ship's vehicle.
    position_hold : bool, optional
        Override the controller's station-keeping setting.
    plant : LinearPlant, optional
        A plant already linearized at this point with this controller's
        sensors (:func:`linear_plant`), to save the linearization.
    eps : float
        Finite-difference step of the linearization and the sensor Jacobian.

    Returns
    -------
    ClosedLoop
        Unpacks as ``sys, roots = closed_loop_system(...)``.

    Examples
    --------
    >>> cl = closed_loop_system(op, ship, fcs)          # doctest: +SKIP
    >>> cl.stable, cl.roots[0]                          # doctest: +SKIP
    """
    import control

    from hla_mj.simulation.operating_point import apply_operating_point
    if fcs is None:
        fcs = FlightControlSystem(ship=ship)
    if position_hold is not None and position_hold != fcs.params.position_hold:
        fcs = FlightControlSystem(fcs.params.with_changes(position_hold=bool(position_hold)))
    if plant is None:
        plant = linear_plant(operating_point, ship, fcs, eps)
    else:
        apply_operating_point(operating_point, ship)
    A, B, Cm, st = plant.select(fcs.params.position_hold, fcs.params.altitude_hold)
    inp = list(plant.inputs)
    Cs = np.vstack([np.eye(len(st)), Cm])
    P = control.ss(A, B, Cs, np.zeros((Cs.shape[0], B.shape[1])), states=list(st), inputs=inp,
                   outputs=list(st) + [f"m_{n}" for n in MEASUREMENTS], name="plant")
    Ak, Bk, Ck, Dk = controller_matrices(fcs.params.at(plant.airspeed), fcs._en,
                                         fcs.params.position_hold, plant.psi0, fcs.params.altitude_hold)
    K = control.ss(Ak, Bk, Ck, Dk, states=[f"i_{c}" for c in CHANNELS],
                   inputs=[f"m_{n}" for n in MEASUREMENTS] + [f"ref_{n}" for n in REFERENCES]
                   + [f"pilot_{c}" for c in CHANNELS],
                   outputs=[f"cmd_{c}" for c in CHANNELS], name="fcs")
    gusts = [n for n in inp if n.startswith("gust")]
    sys = control.interconnect(
        [P, K], inplist=[f"ref_{n}" for n in REFERENCES] + [f"pilot_{c}" for c in CHANNELS] + gusts,
        outlist=list(st) + [f"cmd_{c}" for c in CHANNELS] + [f"m_{n}" for n in MEASUREMENTS],
        inputs=[f"ref_{n}" for n in REFERENCES] + [f"pilot_{c}" for c in CHANNELS] + gusts,
        outputs=list(st) + [f"cmd_{c}" for c in CHANNELS] + [f"m_{n}" for n in MEASUREMENTS],
        name="closed_loop")
    names = tuple(n.split("_", 1)[1] for n in sys.state_labels)     # drop the plant_/fcs_ prefix
    lam, frac = pendulum_fraction(sys.A, names, arm_m=plant.sling_drop)
    order = np.argsort(-lam.real, kind="stable")
    lam_o, frac_o = pendulum_fraction(A, st, arm_m=plant.sling_drop)
    oo = np.argsort(-lam_o.real, kind="stable")
    lam, frac, lam_o, frac_o = lam[order], frac[order], lam_o[oo], frac_o[oo]
    pairs = match_payload_modes(lam_o, frac_o, lam, frac)
    is_pay = np.zeros(len(lam), dtype=bool)
    for _, i in pairs:
        if i >= 0:
            is_pay[i] = True
            is_pay[np.argmin(np.abs(lam - np.conj(lam[i])))] = True
    return ClosedLoop(sys, lam, root_table(lam), lam_o, plant, K, frac, frac_o, names,
                      [(lam_o[k], lam[i] if i >= 0 else None) for k, i in pairs], is_pay)


# ----------------------------------------------------------------------------- named closed-loop modes
def _scaled(s: Mapping[str, np.ndarray], k: float) -> dict:
    out = {key: np.asarray(s[key], dtype=float) * k for key in ("kp", "kd", "ki", "kx", "kh") if key in s}
    out["crossfeed"] = np.asarray(s["crossfeed"], dtype=float)
    return out


def closed_loop_modes(cl: ClosedLoop, fcs: FlightControlSystem, steps: int = 80):
    """The closed-loop roots named by where they come from (a root locus in the loop gain).

    All gains are scaled by ``k`` from 0 (the open loop, whose roots
    :func:`hla_mj.analysis.modes.modes` names, plus six integrator roots at zero) to
    1 (the design); each root is followed along the locus (assignment
    between neighbouring steps), so a closed-loop root carries the name of
    the open-loop mode it moved from (``pitch``, ``sway-yaw 1``,
    ``lateral pendulum``, ...). Roots that start at zero (the integrators
    and the open loop's neutral roots: heading, and the positions with
    position hold) are named ``<channel> loop`` after the channel whose
    integrator dominates their eigenvector; a complex pair formed by two
    roots of different origins carries both names (``roll + sway loop``);
    repeated names are numbered, least stable first.

    Parameters
    ----------
    cl : ClosedLoop
        From :func:`closed_loop_system`.
    fcs : FlightControlSystem
        The controller it was built with.
    steps : int
        Points on the locus (log-spaced in k from 1e-5 to 1).

    Returns
    -------
    hla_mj.analysis.modes.ModeSet
        :class:`hla_mj.analysis.modes.Mode` objects over the closed-loop states
        (``eigenvector``, ``participation`` as for the open loop; ``group``
        that of the origin, or ``"loop"``); JSON with ``as_dicts()``.
    """
    from scipy.optimize import linear_sum_assignment

    from hla_mj.analysis import modes as _modes
    ph, ah = fcs.params.position_hold, fcs.params.altitude_hold
    _, _, _, st = cl.plant.select(ph, ah)
    lin = cl.plant.model.submodel(states=st)
    ol_modes = _modes.modes(lin)
    s1 = fcs.params.at(cl.plant.airspeed)
    en = fcs._en

    def eig(k):
        A, _ = closed_loop_matrix(cl.plant, _scaled(s1, k), en, ph, altitude_hold=ah)
        return np.linalg.eigvals(A)

    lam = eig(0.0)
    n = len(lam)
    # names at k = 0: the open-loop modes (a pair's name on both roots); the rest start at zero
    names = [None] * n
    ol = [(m.eigenvalue, m) for m in ol_modes] + [(np.conj(m.eigenvalue), m) for m in ol_modes
                                                  if m.kind == "oscillatory"]
    zero_tol = 1e-5
    cand = [i for i in range(n) if abs(lam[i]) >= zero_tol]
    if ol and cand:
        D = np.array([[abs(lam[i] - e) for e, _ in ol] for i in cand])
        r, c = linear_sum_assignment(D)
        for a, b in zip(r, c):
            if D[a, b] < 1e-4 * max(1.0, abs(lam[cand[a]])):
                names[cand[a]] = ol[b][1]
    track = lam.copy()
    for k in np.concatenate([np.logspace(-5, 0, steps)]):
        nxt = eig(float(k))
        D = np.abs(track[:, None] - nxt[None, :])
        r, c = linear_sum_assignment(D)
        new = np.empty_like(track)
        new[r] = nxt[c]
        track = new
    # closed-loop eigenvectors at k = 1, in the order of `track`
    lam1, V = np.linalg.eig(cl.sys.A)
    D = np.abs(track[:, None] - lam1[None, :])
    r, c = linear_sum_assignment(D)
    vec = np.empty((len(lam1), n), dtype=complex)
    vec[:, r] = V[:, c]
    states = cl.states
    iint = [states.index(f"i_{ch}") for ch in CHANNELS]
    out, used = [], {}
    done = np.zeros(n, dtype=bool)
    for i in np.argsort(-track.real, kind="stable"):
        if done[i]:
            continue
        s = complex(track[i])
        osc = abs(s.imag) > 1e-9 * max(1.0, abs(s))
        if osc:
            j = int(np.argmin(np.abs(track - np.conj(s)) + np.where(done, np.inf, 0.0)
                              + np.where(np.arange(n) == i, np.inf, 0.0)))
            done[j] = True
            if s.imag < 0:
                s, i = np.conj(s), j
        done[i] = True
        v = vec[:, i]
        w = np.abs(v[iint])
        loop = f"{CHANNELS[int(np.argmax(w))]} loop"
        origins = [names[i]] + ([names[j]] if osc else [])
        labels = sorted({o.name if o is not None else loop for o in origins})
        name = " + ".join(labels)         # a pair formed by roots of two origins names both
        groups = {o.group for o in origins if o is not None}
        group = groups.pop() if len(groups) == 1 and None not in origins else "loop"
        used[name] = used.get(name, 0) + 1
        part = {}
        try:
            veh, pay = _modes._participation(lin, states, v, s)
            part = _modes._norm_dict({**veh, **pay})
        except Exception:  # pragma: no cover - naming helpers of another module
            pass
        m = _modes.Mode(name, s, "oscillatory" if osc else "real", group, v, states, participation=part)
        out.append(m)
    # number duplicate names in order of stability (least stable first)
    count: dict = {}
    for m in out:
        if used[m.name] > 1:
            count[m.name] = count.get(m.name, 0) + 1
            m.name = f"{m.name} ({count[m.name]})"
    return _modes.ModeSet(out, lin)


@dataclass
class ClosedLoopAnalysis:
    """Trim, closed-loop linear model and named closed-loop modes of one condition."""
    config: str
    speed_ft_s: float
    operating_point: Any
    closed_loop: ClosedLoop
    modes: Any
    controller_file: str
    position_hold: bool
    timestep_s: float
    #: Set when the airspeed is beyond the schedule's ends (the gains held there).
    schedule_note: str | None = None

    def as_dict(self) -> dict:
        """The JSON of ``hla-mj modes`` (open loop) with the closed-loop fields added."""
        op = self.operating_point
        return {"config": self.config, "speed_ft_s": self.speed_ft_s, "timestep_s": self.timestep_s,
                "closed_loop": True, "controller_file": self.controller_file,
                **({"schedule_note": self.schedule_note} if self.schedule_note else {}),
                "position_hold": self.position_hold, "stable": self.closed_loop.stable,
                "states": list(self.closed_loop.states),
                "trim_max_residual_accel": float(op.max_residual) if op is not None else None,
                "modes": self.modes.as_dicts(),
                "open_loop_roots": [[float(z.real), float(z.imag)] for z in self.closed_loop.open_loop_poles],
                "payload_modes": [{"open_loop": [float(a.real), float(a.imag)],
                                   "closed_loop": None if b is None else [float(b.real), float(b.imag)]}
                                  for a, b in self.closed_loop.payload_modes]}


def closed_loop_analysis(config: str = "unloaded", speed_ft_s: float = 44.0, *, vehicle=None,
                         controller: FCSParams | str | Path | None = None,
                         position_hold: bool | None = None, dt: float | None = None,
                         check_limits: bool = True, **trim_kw) -> ClosedLoopAnalysis:
    """Trim, close the loops and name the closed-loop modes (for ``hla-mj modes --closed-loop``).

    Parameters
    ----------
    config : {"unloaded", "loaded", "slung"}
    speed_ft_s : float
        Axial flight speed, ft/s.
    vehicle : Vehicle, optional
    controller : FCSParams or path, optional
        Default the ``controller.toml`` beside the vehicle file.
    position_hold : bool, optional
        Override the file's station-keeping setting.
    dt : float, optional
        Physics timestep, s (the roots do not depend on it).
    check_limits : bool
        Passed to :func:`hla_mj.analysis.trim.trim`.
    """
    from hla_mj.analysis.trim import trimmed
    with trimmed(config, speed_ft_s, vehicle=vehicle, dt=dt, check_limits=check_limits,
                 **trim_kw) as (ship, op):
        fcs = FlightControlSystem(controller, ship=ship, position_hold=position_hold)
        cl = closed_loop_system(op, ship, fcs)
        ms = closed_loop_modes(cl, fcs)
        return ClosedLoopAnalysis(config, float(speed_ft_s), op, cl, ms,
                                  str(fcs.params.source.get("file", "")), fcs.params.position_hold,
                                  float(ship.model.opt.timestep), schedule_note(fcs.params, cl.plant.airspeed))
