"""Characteristic roots and modes in the paper's notation (Sec. III, Table 2, Figs. 6-7).

Notation
--------
A real root ``s = -1/T`` is written ``(1/T)``: positive 1/T is a stable
subsidence, negative a divergence. A complex pair is ``[zeta, omega]``,
``s^2 + 2 zeta omega s + omega^2``. Time to half amplitude is ``0.693 T``
(real) or ``0.693 / (zeta omega)`` (pair); unstable roots give the time to
double amplitude instead.

Naming
------
:func:`modes` names each root from its eigenvector, in the states of
:mod:`hla_mj.analysis.linearize`:

1. *Neutral roots.* States whose column of ``A`` is zero (nothing depends
   on them: position x, y, h, and heading psi in calm air) are split off
   first, exactly (the system is block triangular); each is a zero root
   named for its state: ``north position``, ``east position``,
   ``altitude``, ``heading``. Any other root with ``|s| < zero_tol`` (the
   common heading of hull and slung payload) is named for its largest
   state the same way.
2. *Participation.* Each eigenvector is measured per degree of freedom in
   comparable, angle-like units: vehicle translations as velocity over
   ``V = max(U0, |s| L/2)`` (U0 airspeed, L hull length; alpha- and
   beta-like), rotations as the attitude angles phi, theta, psi; payload
   motion relative to the hull as relative position over the sling drop and
   relative attitude. Participation vectors are normalized to their largest
   entry.
3. *Payload or vehicle.* With a slung payload, as many roots as the payload
   has states (12) are payload modes: those with the largest share of
   relative (payload-to-hull) motion.
4. *Longitudinal or lateral.* As many vehicle roots as there are
   longitudinal states (u, w, q, theta: 4) are longitudinal: those with the
   largest share of surge, heave and pitch; the rest are lateral. Payload
   roots likewise (x, z, pitch relative motion: 6 roots).
5. *Names.* Longitudinal: the real root with the most surge is ``surge``;
   of the others the real root with the most heave is ``heave``; the pair
   is ``pitch`` (two remaining real roots: ``pitch 1``, the less stable,
   and ``pitch 2``). Lateral: the pair is ``roll``; the real roots are
   ``sway-yaw 1`` (the larger s: the divergent one when one diverges, as in
   the paper) and ``sway-yaw 2``. Payload lateral: the pair with the most
   relative yaw is ``yaw vibration``, of the other two the slower is
   ``lateral pendulum``, the faster ``roll vibration``; payload
   longitudinal: most relative heave ``heave vibration``, then
   ``longitudinal pendulum`` (slower) and ``pitch vibration`` (faster).
   Shapes the paper does not have get descriptive names: a second
   longitudinal pair ``surge-heave``, a second lateral pair ``sway-yaw``,
   roll split into ``roll 1``/``roll 2``, overdamped payload roots
   ``payload ... subsidence k``.

The naming is structural (it does not look at the values), so it holds
while the vehicle parameters are being calibrated: e.g. ``sway-yaw 1`` is
named the less stable sway-yaw root whether or not it diverges yet.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np
import scipy.linalg

from hla_mj.analysis.damping import damping_shares
from hla_mj.analysis.linear_model import (
    DRIVE_TRAIN_STATES,
    LONGITUDINAL_STATES,
    PAYLOAD_LONGITUDINAL_STATES,
    STATE_UNITS,
    TPP_STATES,
    LinearModel,
)
from hla_mj.core import units

__all__ = ["Mode", "ModeSet", "modes", "analyze", "ModalAnalysis", "VEHICLE_MODE_NAMES", "PAYLOAD_MODE_NAMES", "NEUTRAL_NAMES", "TABLE2_LINES"]

VEHICLE_MODE_NAMES = ("surge", "heave", "pitch", "sway-yaw 1", "sway-yaw 2", "roll")
PAYLOAD_MODE_NAMES = ("lateral pendulum", "longitudinal pendulum", "yaw vibration", "heave vibration",
                      "roll vibration", "pitch vibration")
NEUTRAL_NAMES = {"x": "north position", "y": "east position", "h": "altitude", "psi": "heading",
                 "u": "neutral surge", "v": "neutral sway", "w": "neutral heave", "r": "neutral yaw rate",
                 "phi": "roll attitude", "theta": "pitch attitude", "psi_p": "heading",
                 "x_p": "payload x position", "y_p": "payload y position", "z_p": "payload z position"}
_ORDER = ("surge", "heave", "pitch", "pitch 1", "pitch 2", "sway-yaw 1", "sway-yaw 2", "sway-yaw", "roll",
          "roll 1", "roll 2") + PAYLOAD_MODE_NAMES
_LN2 = math.log(2.0)
#: The rotors' states (flapping, drive trains), whose roots are named apart ("flapping k",
#: "drive train k"; group "rotor").
_ROTOR_STATES = frozenset(TPP_STATES) | frozenset(DRIVE_TRAIN_STATES)

#: Vehicle degrees of freedom: (participation key, state, kind).
_VEH_DOF = (("surge", "u", "vel"), ("sway", "v", "vel"), ("heave", "w", "vel"),
            ("roll", "phi", "ang"), ("pitch", "theta", "ang"), ("yaw", "psi", "ang"))
_VEH_LON = ("surge", "heave", "pitch")
#: Payload relative degrees of freedom: (key, payload state, hull state to subtract, kind).
_PAY_DOF = (("payload x", "x_p", None, "pos"), ("payload y", "y_p", None, "pos"),
            ("payload z", "z_p", None, "pos"), ("payload roll", "phi_p", "phi", "ang"),
            ("payload pitch", "theta_p", "theta", "ang"), ("payload yaw", "psi_p", "psi", "ang"))
_PAY_LON = ("payload x", "payload z", "payload pitch")


# --------------------------------------------------------------------------- the mode
@dataclass
class Mode:
    """One characteristic root (a real root or a complex pair).

    Attributes
    ----------
    name : str
    eigenvalue : complex
        1/s; for a pair, the root with positive imaginary part.
    kind : {"real", "oscillatory", "neutral"}
    group : str
        ``longitudinal``, ``lateral``, ``payload longitudinal``,
        ``payload lateral`` or ``neutral``.
    eigenvector : ndarray (n,), complex
        Over ``states`` (SI), normalized to unit largest participation.
    states : tuple of str
    participation : dict
        Degree of freedom -> normalized magnitude (see the module doc).
    modal_ratios : dict
        The paper's ratios and phases for this mode.
    damping_share : dict or None
        Component -> share of the decay rate (see :func:`hla_mj.analysis.damping.damping_shares`).
    decay_rate_contribution : dict or None
        Component -> its part of ``-Re s``, 1/s.
    derivative_share : dict or None
        Component -> share of the mode's classical damping derivative
        (X_u surge, Z_w heave, M_q pitch, L_p roll, N_r sway-yaw).
    """
    name: str
    eigenvalue: complex
    kind: str
    group: str
    eigenvector: np.ndarray
    states: tuple
    participation: dict = field(default_factory=dict)
    modal_ratios: dict = field(default_factory=dict)
    damping_share: dict | None = None
    decay_rate_contribution: dict | None = None
    derivative_share: dict | None = None
    _left: np.ndarray | None = field(default=None, repr=False)
    _right_kept: np.ndarray | None = field(default=None, repr=False)
    _kept: tuple | None = field(default=None, repr=False)

    @property
    def oscillatory(self) -> bool:
        return self.kind == "oscillatory"

    @property
    def inv_T(self) -> float:
        """1/T of a real root, 1/s (positive stable)."""
        return float(-self.eigenvalue.real)

    @property
    def omega(self) -> float:
        """Undamped natural frequency of a pair, rad/s."""
        return float(abs(self.eigenvalue))

    @property
    def zeta(self) -> float:
        """Damping ratio of a pair (negative unstable)."""
        w = abs(self.eigenvalue)
        return float(-self.eigenvalue.real / w) if w > 0 else 0.0

    @property
    def stable(self) -> bool:
        return bool(self.eigenvalue.real < 0.0)

    @property
    def time_to_half_s(self) -> float:
        """Time to half amplitude, s (inf for neutral or unstable roots)."""
        sr = -self.eigenvalue.real
        return float(_LN2 / sr) if sr > 0 else float("inf")

    @property
    def time_to_double_s(self) -> float:
        """Time to double amplitude, s (inf for neutral or stable roots)."""
        sr = self.eigenvalue.real
        return float(_LN2 / sr) if sr > 0 else float("inf")

    def notation(self) -> str:
        """The paper's shorthand: ``(1/T)`` or ``[zeta, omega]``."""
        if self.kind == "oscillatory":
            return f"[{self.zeta:.3f}, {self.omega:.3f}]"
        return f"({self.inv_T:.4f})"

    def as_dict(self) -> dict:
        """JSON-ready, units in the keys."""
        lam = self.eigenvalue
        out = {"name": self.name, "eigenvalue": [float(lam.real), float(lam.imag)],
               "kind": self.kind, "group": self.group, "notation": self.notation()}
        if self.kind == "oscillatory":
            out["zeta"] = self.zeta
            out["omega_rad_s"] = self.omega
            out["period_s"] = float(2 * math.pi / lam.imag) if lam.imag else float("inf")
        else:
            out["inv_T_1_s"] = self.inv_T
        if lam.real < 0:
            out["time_to_half_amplitude_s"] = self.time_to_half_s
        elif lam.real > 0:
            out["time_to_double_amplitude_s"] = self.time_to_double_s
        out["modal_ratios"] = self.modal_ratios
        out["participation"] = {k: round(float(v), 4) for k, v in self.participation.items()}
        if self.damping_share is not None:
            out["damping_share"] = {k: round(float(v), 4) for k, v in self.damping_share.items()}
            out["decay_rate_contribution_1_s"] = {k: float(v) for k, v in
                                                  self.decay_rate_contribution.items()}
        if self.derivative_share is not None:
            out["derivative_share"] = {k: (round(v, 4) if isinstance(v, float) else v)
                                       for k, v in self.derivative_share.items()}
        return out


class ModeSet(list):
    """The modes of one linear model, in the paper's order (a list of :class:`Mode`)."""

    def __init__(self, items: Iterable[Mode] = (), lin: LinearModel | None = None):
        super().__init__(items)
        self.lin = lin

    def names(self) -> list[str]:
        return [m.name for m in self]

    def get(self, name: str) -> Mode | None:
        """The mode of that name, or None."""
        for m in self:
            if m.name == name:
                return m
        return None

    def __getitem__(self, key):
        if isinstance(key, str):
            m = self.get(key)
            if m is None:
                raise KeyError(f"no mode named {key!r}; modes: {self.names()}")
            return m
        return super().__getitem__(key)

    def as_dicts(self) -> list[dict]:
        return [m.as_dict() for m in self]


# --------------------------------------------------------------------------- roots
def _scales(lin: LinearModel, names: Sequence[str]) -> np.ndarray:
    """Scale of each state for the zero-column test (units of 1/s after scaling)."""
    V = max(lin.airspeed, 1.0)
    out = []
    for n in names:
        u = STATE_UNITS[n]
        # the rotor states: a shaft's speed relative to a rotor's rated (about 20 rad/s), a
        # governor's torque relative to a rotor's hover torque (about 1e4 N m)
        out.append({"m/s": 1.0 / V, "m": 1.0 / lin.ref_length, "rad": 1.0, "rad/s": 1.0,
                    "rad/s shaft": 1.0 / 20.0, "N m": 1e-4}[u])
    return np.array(out)


def _split_neutral_states(A: np.ndarray, scale: np.ndarray, tol: float) -> list[int]:
    """Indices of states that feed nothing (zero columns), found iteratively."""
    As = (scale[:, None] * A) / scale[None, :]
    n = len(A)
    kept = list(range(n))
    removed: list[int] = []
    changed = True
    while changed:
        changed = False
        for j in list(kept):
            if np.max(np.abs(As[kept, j])) < tol:
                kept.remove(j)
                removed.append(j)
                changed = True
    return removed


def _participation(lin: LinearModel, st: Sequence[str], vec: np.ndarray, lam: complex) -> tuple[dict, dict]:
    """Vehicle and payload-relative participation (unnormalized magnitudes)."""
    ix = {s: i for i, s in enumerate(st)}
    V = max(lin.airspeed, abs(lam) * lin.ref_length, 1e-6)
    veh, pay = {}, {}
    for key, s, kind in _VEH_DOF:
        if s in ix:
            veh[key] = abs(vec[ix[s]]) / (V if kind == "vel" else 1.0)
    for key, s, hs, kind in _PAY_DOF:
        if s in ix:
            x = vec[ix[s]]
            if hs is not None and hs in ix:
                x = x - vec[ix[hs]]
            pay[key] = abs(x) / (lin.payload_ref_length if kind == "pos" else 1.0)
    return veh, pay


def _norm_dict(d: dict) -> dict:
    m = max(d.values()) if d else 0.0
    return {k: (v / m if m > 0 else 0.0) for k, v in d.items()}


def _share(d: dict, keys: Iterable[str]) -> float:
    tot = sum(v * v for v in d.values())
    return sum(d.get(k, 0.0) ** 2 for k in keys) / tot if tot > 0 else 0.0


def _take(cands: list[dict], n: int, score) -> tuple[list[dict], list[dict]]:
    """The candidates with the highest score covering n roots (pairs count 2)."""
    order = sorted(cands, key=score, reverse=True)
    chosen, rest, count = [], [], 0
    for c in order:
        w = 2 if c["osc"] else 1
        if count + w <= n:
            chosen.append(c)
            count += w
        else:
            rest.append(c)
    return chosen, rest


def modes(lin: LinearModel, *, zero_tol: float = 1e-5) -> ModeSet:
    """Roots of ``lin.A`` (its selected states), named (see the module doc).

    Parameters
    ----------
    lin : LinearModel
        SI model from :func:`hla_mj.analysis.linearize.linearize`.
    zero_tol : float
        Roots with ``|s|`` below this (1/s) are neutral.

    Returns
    -------
    ModeSet
        Vehicle modes, payload modes, then neutral roots.
    """
    if lin.units != "SI":
        raise ValueError("modes() needs the SI model (LinearModel.units == 'SI')")
    st = lin.states
    A = lin.A
    n = len(st)
    scale = _scales(lin, st)
    removed = _split_neutral_states(A, scale, 1e-5)
    kept = [i for i in range(n) if i not in removed]
    out: list[Mode] = []
    for j in removed:
        vec = np.zeros(n, complex)
        vec[j] = 1.0
        out.append(Mode(NEUTRAL_NAMES.get(st[j], f"neutral ({st[j]})"), complex(A[j, j], 0.0), "neutral",
                        "neutral", vec, st, participation={st[j]: 1.0}))
    AK = A[np.ix_(kept, kept)]
    lam, Wl, Vr = scipy.linalg.eig(AK, left=True, right=True)
    cands = []
    for k in range(len(lam)):
        l = complex(lam[k])
        im_tol = 1e-9 * max(1.0, abs(l))
        if l.imag < -im_tol:
            continue
        osc = l.imag > im_tol
        if not osc:
            l = complex(l.real, 0.0)
        vk = Vr[:, k]
        wk = Wl[:, k]
        vec = np.zeros(n, complex)
        vec[kept] = vk
        if removed and abs(l) > zero_tol:
            # lambda v_R = A_RK v_K + A_RR v_R (A_RR nilpotent: removal order)
            A_RR = A[np.ix_(removed, removed)]
            vec[removed] = np.linalg.solve(l * np.eye(len(removed)) - A_RR, A[np.ix_(removed, kept)] @ vk)
        veh, pay = _participation(lin, st, vec, l)
        cands.append({"lam": l, "osc": osc, "vec": vec, "left": wk, "right": vk, "veh": veh, "pay": pay})

    neutral = [c for c in cands if abs(c["lam"]) < zero_tol]
    dyn = [c for c in cands if abs(c["lam"]) >= zero_tol]
    for c in neutral:
        sc = np.abs(c["vec"]) * scale
        j = int(np.argmax(sc))
        out.append(_mk(c, NEUTRAL_NAMES.get(st[j], f"neutral ({st[j]})"), "neutral", lin, st, kept))
        out[-1].kind = "neutral"

    # the rotors' own roots (flapping, drive trains: [rotor] flapping, [drive_train]): as many
    # as their states, those lying most in them; named apart, never as vehicle or payload modes
    rot = [i for i in kept if st[i] in _ROTOR_STATES]
    if rot:
        def rot_score(c):
            v = (np.abs(c["vec"]) * scale) ** 2
            return float(v[rot].sum() / v.sum()) if v.sum() > 0 else 0.0
        rot_c, dyn = _take(dyn, len(rot), rot_score)
        rot_c.sort(key=lambda c: c["lam"].real)
        count = {}
        for c in rot_c:
            v = (np.abs(c["vec"]) * scale) ** 2
            kind = "flapping" if sum(v[i] for i in rot if st[i] in TPP_STATES) >= 0.5 * v[rot].sum() \
                else "drive train"
            count[kind] = count.get(kind, 0) + 1
            out.append(_mk(c, f"{kind} {count[kind]}", "rotor", lin, st, kept))

    n_pay = sum(1 for i in kept if st[i].endswith("_p"))
    has_hull = any(s in st for s in ("u", "v", "w"))
    if has_hull and n_pay:
        def rel_score(c):
            a = sum(v * v for v in c["pay"].values())
            b = sum(v * v for v in c["veh"].values())
            return a / (a + b) if a + b > 0 else 0.0
        pay_c, veh_c = _take(dyn, n_pay, rel_score)
    elif n_pay:
        pay_c, veh_c = dyn, []
    else:
        pay_c, veh_c = [], dyn

    named: list[Mode] = []
    n_lon = sum(1 for i in kept if st[i] in LONGITUDINAL_STATES)
    lon, lat = _take(veh_c, n_lon, lambda c: _share(c["veh"], _VEH_LON))
    named += _name_vehicle_lon(lon, lin, st, kept)
    named += _name_vehicle_lat(lat, lin, st, kept)
    n_plon = sum(1 for i in kept if st[i] in PAYLOAD_LONGITUDINAL_STATES)
    plon, plat = _take(pay_c, n_plon, lambda c: _share(c["pay"], _PAY_LON))
    named += _name_payload(plon, "payload longitudinal", "payload z", "heave vibration",
                           ("longitudinal pendulum", "pitch vibration"), lin, st, kept)
    named += _name_payload(plat, "payload lateral", "payload yaw", "yaw vibration",
                           ("lateral pendulum", "roll vibration"), lin, st, kept)
    rank = {nm: i for i, nm in enumerate(_ORDER)}
    named.sort(key=lambda m: (rank.get(m.name, len(rank)), -m.eigenvalue.real))
    ms = ModeSet(named + out, lin)
    for m in ms:
        m.modal_ratios = _modal_ratios(m, lin, ms)
    return ms


def _mk(c: dict, name: str, group: str, lin, st, kept) -> Mode:
    part = {**_norm_dict(c["veh"]), **_norm_dict(c["pay"])} if c["veh"] or c["pay"] else {}
    if c["veh"] and c["pay"]:
        # one scale for both: normalize jointly
        allp = {**c["veh"], **c["pay"]}
        part = _norm_dict(allp)
    vec = c["vec"]
    big = max(part, key=part.get) if part else None
    # normalize the eigenvector so the largest participating DOF is 1 with zero phase
    ix = {s: i for i, s in enumerate(st)}
    key_state = {k: s for k, s, _ in _VEH_DOF} | {k: s for k, s, _, _ in _PAY_DOF}
    if big is not None and key_state[big] in ix and abs(vec[ix[key_state[big]]]) > 0:
        ref = vec[ix[key_state[big]]]
        vec = vec / ref * (abs(ref) / np.max(np.abs(vec)))
    kind = "oscillatory" if c["osc"] else "real"
    return Mode(name, c["lam"], kind, group, vec, st, participation=part,
                _left=c["left"], _right_kept=c["right"], _kept=tuple(kept))


def _name_vehicle_lon(cands, lin, st, kept) -> list[Mode]:
    out = []
    pairs = [c for c in cands if c["osc"]]
    reals = [c for c in cands if not c["osc"]]
    rel = lambda c, k: _norm_dict(c["veh"]).get(k, 0.0)
    if reals:
        s = max(reals, key=lambda c: rel(c, "surge") - rel(c, "heave"))
        out.append(_mk(s, "surge", "longitudinal", lin, st, kept))
        reals = [c for c in reals if c is not s]
    if reals:
        h = max(reals, key=lambda c: rel(c, "heave") - rel(c, "pitch"))
        out.append(_mk(h, "heave", "longitudinal", lin, st, kept))
        reals = [c for c in reals if c is not h]
    if pairs:
        p = max(pairs, key=lambda c: rel(c, "pitch"))
        out.append(_mk(p, "pitch", "longitudinal", lin, st, kept))
        for c in pairs:
            if c is not p:
                out.append(_mk(c, "surge-heave", "longitudinal", lin, st, kept))
    if reals:
        reals.sort(key=lambda c: -c["lam"].real)
        if len(reals) == 1:
            out.append(_mk(reals[0], "pitch", "longitudinal", lin, st, kept))
        else:
            for i, c in enumerate(reals):
                out.append(_mk(c, f"pitch {i + 1}", "longitudinal", lin, st, kept))
    return out


def _name_vehicle_lat(cands, lin, st, kept) -> list[Mode]:
    out = []
    pairs = [c for c in cands if c["osc"]]
    reals = [c for c in cands if not c["osc"]]
    rel = lambda c, k: _norm_dict(c["veh"]).get(k, 0.0)
    if pairs:
        r = max(pairs, key=lambda c: rel(c, "roll"))
        out.append(_mk(r, "roll", "lateral", lin, st, kept))
        for c in pairs:
            if c is not r:
                out.append(_mk(c, "sway-yaw", "lateral", lin, st, kept))
    elif len(reals) >= 4:
        # roll split into two subsidences: the two real roots with the most roll
        rr = sorted(reals, key=lambda c: -rel(c, "roll"))[:2]
        rr.sort(key=lambda c: -c["lam"].real)
        for i, c in enumerate(rr):
            out.append(_mk(c, f"roll {i + 1}", "lateral", lin, st, kept))
        reals = [c for c in reals if all(c is not x for x in rr)]
    reals.sort(key=lambda c: -c["lam"].real)
    for i, c in enumerate(reals):
        out.append(_mk(c, f"sway-yaw {i + 1}", "lateral", lin, st, kept))
    return out


def _name_payload(cands, group, key, single, pair_names, lin, st, kept) -> list[Mode]:
    out = []
    pairs = [c for c in cands if c["osc"]]
    reals = [c for c in cands if not c["osc"]]
    rel = lambda c, k: _norm_dict(c["pay"]).get(k, 0.0)
    if pairs:
        s = max(pairs, key=lambda c: rel(c, key))
        out.append(_mk(s, single, group, lin, st, kept))
        rest = sorted([c for c in pairs if c is not s], key=lambda c: abs(c["lam"]))
        for i, c in enumerate(rest):
            nm = pair_names[i] if i < len(pair_names) else f"{group} oscillation {i + 1}"
            out.append(_mk(c, nm, group, lin, st, kept))
    for i, c in enumerate(sorted(reals, key=lambda c: -c["lam"].real)):
        out.append(_mk(c, f"{group} subsidence {i + 1}", group, lin, st, kept))
    return out


# --------------------------------------------------------------------------- modal ratios
def _ratio(a: complex, b: complex) -> float | None:
    return float(abs(a) / abs(b)) if abs(b) > 0 else None


def wrap_phase_deg(x: float) -> float:
    """A phase in (-180, 180] deg (331 is -29: a lag of 29 deg, not a lead of 331)."""
    return 180.0 - (180.0 - float(x)) % 360.0


def _lead_deg(a: complex, b: complex) -> float | None:
    """Phase by which a leads b, deg in (-180, 180] (negative: a lags b)."""
    if abs(a) == 0 or abs(b) == 0:
        return None
    return wrap_phase_deg(np.degrees(np.angle(a / b)))


def _modal_ratios(m: Mode, lin: LinearModel, ms: ModeSet) -> dict:
    ix = {s: i for i, s in enumerate(m.states)}
    v = m.eigenvector
    g = lambda s: v[ix[s]] if s in ix else None
    U0 = lin.airspeed
    out: dict = {}
    u, vv, w, th, ph, ps, p = g("u"), g("v"), g("w"), g("theta"), g("phi"), g("psi"), g("p")
    alpha = (w / U0) if (w is not None and U0 > 0.1) else None
    beta = (vv / U0) if (vv is not None and U0 > 0.1) else None
    r4 = lambda x: None if x is None else round(x, 4)
    if m.name == "surge" and u is not None and abs(u) > 0:
        out["u_v_w"] = [r4(_ratio(x, u)) if x is not None else None for x in (u, vv, w)]
    if m.name == "heave" and w is not None and abs(w) > 0:
        out["u_v_w"] = [r4(_ratio(x, w)) if x is not None else None for x in (u, vv, w)]
        if alpha is not None and th is not None:
            out["theta_to_alpha"] = r4(_ratio(th, alpha))
    vehicle = m.group in ("longitudinal", "lateral")
    if vehicle and m.name.startswith("pitch") and th is not None:
        if alpha is not None:
            out["alpha_to_theta"] = r4(_ratio(alpha, th))
        if m.kind == "oscillatory":
            if w is not None:
                out["theta_leads_w_deg"] = r4(_lead_deg(th, w))
            if u is not None:
                out["theta_leads_u_deg"] = r4(_lead_deg(th, u))
        if "theta_p" in ix and alpha is not None:
            out["alpha_h_theta_h_theta_p"] = [r4(_ratio(alpha, th)), 1.0, r4(_ratio(g("theta_p"), th))]
    if vehicle and m.name.startswith("sway-yaw") and ps is not None and abs(ps) > 0:
        if beta is not None:
            out["beta_to_psi"] = r4(_ratio(beta, ps))
        if ph is not None:
            out["phi_to_psi"] = r4(_ratio(ph, ps))
    if vehicle and m.name.startswith("roll") and ph is not None and p is not None and abs(p) > 0:
        if beta is not None:
            out["beta_to_phi"] = r4(_ratio(beta, ph))
        if vv is not None:
            # v_cg = -p (z_cg - z_c): centre of rotation below the c.v. (FRD z)
            z_c = lin.cg_b[2] + (vv / p).real
            out["roll_center_below_cv_ft"] = r4(float(z_c / units.FT))
    if m.group.startswith("payload") and "u" in ix:
        pairs = {"heave vibration": ("w", "w_p"), "lateral pendulum": ("v", "v_p"),
                 "longitudinal pendulum": ("u", "u_p"), "yaw vibration": ("r", "r_p"),
                 "roll vibration": ("p", "p_p"), "pitch vibration": ("q", "q_p")}
        if m.name in pairs:
            a, b = pairs[m.name]
            out[f"{a}_h_to_{b}"] = r4(_ratio(g(a), g(b)))
            out[f"{a}_h_leads_{b}_deg"] = r4(_lead_deg(g(a), g(b)))
    return out





# --------------------------------------------------------------------------- one analysis
@dataclass
class ModalAnalysis:
    """Trim, linear model and modes of one configuration at one speed."""
    config: str
    speed_ft_s: float
    operating_point: object
    lin: LinearModel
    modes: ModeSet
    timestep_s: float

    def as_dict(self) -> dict:
        op = self.operating_point
        return {"config": self.config, "speed_ft_s": self.speed_ft_s, "timestep_s": self.timestep_s,
                "states": list(self.lin.states),
                "trim_max_residual_accel": float(op.max_residual) if op is not None else None,
                "modes": self.modes.as_dicts()}


def analyze(config: str = "unloaded", speed_ft_s: float = 44.0, *, vehicle=None, dt: float | None = None,
            shares: bool = True, states="all", check_limits: bool = True, **trim_kw) -> ModalAnalysis:
    """Trim, linearize and name the modes of a configuration.

    Parameters
    ----------
    config : {"unloaded", "loaded", "slung", "payload-only"}
    speed_ft_s : float
        Axial flight speed, ft/s (payload-only: the air speed past the held hull).
    vehicle : Vehicle, optional
    dt : float, optional
        Physics timestep, s (the roots do not depend on it).
    shares : bool
        Compute each mode's damping shares by component.
    states : see :func:`hla_mj.analysis.linearize.linearize`
    check_limits : bool
        Passed to :func:`hla_mj.analysis.trim.trim`.
    """
    from hla_mj.analysis.linearize import linearize
    from hla_mj.analysis.trim import trimmed
    with trimmed(config, speed_ft_s, vehicle=vehicle, dt=dt, check_limits=check_limits,
                 **trim_kw) as (ship, op):
        lin = linearize(op, ship, states=states)
        ms = modes(lin)
        if shares:
            damping_shares(ms, ship)
        return ModalAnalysis(config, float(speed_ft_s), op, lin, ms, float(ship.model.opt.timestep))


# --------------------------------------------------------------------------- Table 2
#: Table 2 lines: key -> (published table, configuration, mode kind).
TABLE2_LINES = {
    "a": ("a_unloaded", "unloaded", "vehicle"),
    "b": ("b_loaded_rigid", "loaded", "vehicle"),
    "c": ("c_coupled_vehicle_modes", "slung", "vehicle"),
    "d": ("d_slung_load_only", "payload-only", "payload"),
    "e": ("e_coupled_payload_modes", "slung", "payload"),
}




























