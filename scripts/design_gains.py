"""Design the default flight-control gains from the linear models; write controller.toml.

The paper's six loops (Fig. 3 pattern: attitude and body-rate feedback,
proportional + integral forward path in roll, pitch and yaw; proportional
+ integral velocity hold in surge, sway and heave) are designed here with
python-control from the current plant, so that re-running after a change of
the vehicle file (calibration) re-designs them::

    python scripts/design_gains.py             # design, check, write models/bqr/controller.toml
    python scripts/design_gains.py --check     # only check the existing file against the targets
    python scripts/design_gains.py --out FILE  # write elsewhere
    python scripts/design_gains.py --extend 120,140   # add breakpoints, keep the existing ones' gains

Method (pole placement on each axis, then refinement on the coupled closed loops)
--------------------------------------------------------------------------------
1. Trim and linearize (:func:`hla_mj.analysis.linearize.linearize` through
   :func:`hla_mj.control.fcs.linear_plant`: mixer commands in, the controller's own
   sensors out) the unloaded, loaded and slung vehicles at each schedule
   airspeed (``SPEEDS_FT_S``: 0, 22, 44, 72, 100 ft/s; ``--extend`` adds 120 and
   140 ft/s, the envelope's end, to a written file, designing only the new
   breakpoints by the same steps and keeping every existing breakpoint's gains
   and limits, so that what flew before flies the same).
2. Seed (root locus of each axis alone): take each loop's single-axis model
   from the full matrices, attitude ``x'' = a_r x' + a_x x + b u`` (``a_r``,
   ``a_x``: the rate and attitude derivatives of the axis' body rate, ``b``:
   the command's angular acceleration) or velocity ``v' = a_v v + b u``. One
   gain set serves all three loadings (the schedule is against airspeed
   only), so the design model is their mean (``b`` geometric, ``a``
   arithmetic). Place the poles: attitude loops (Kp e - Kd rate + Ki int e)
   at ``(s^2 + 2 zeta w s + w^2)(s + rho w)``, velocity loops (PI) at
   ``s^2 + 2 zeta w s + w^2``, position loops (hover station keeping) at
   ``w / 4`` around them, with ``w`` from ``NOMINAL`` (well under the slung
   payload's pendulum frequencies, ~1.3-1.5 rad/s), lowered if a design-size
   step (3 deg, 3 ft/s) would need more than the output-limit headroom.
3. Refine (the axes are strongly coupled: heave and surge with pitch, sway
   with roll and yaw): at each airspeed, one log-multiplier per gain is
   adjusted (Nelder-Mead, restarted, continued from the previous airspeed)
   to minimise the violation of design margins a little beyond the targets
   (hull-mode damping >= ``ZETA_DESIGN``, hull roots left of
   ``-SIGMA_DESIGN``, each loop's reference-to-sensor response >= -3 dB up
   to ``BANDWIDTH_DESIGN`` x its bandwidth target and below ``PEAK_DESIGN``,
   payload-mode damping not below the open loop's), summed over the three
   loadings' full coupled closed loops (and, at hover, with position hold),
   plus an authority penalty and a small pull towards the seed.
4. Check every target on the ``control.interconnect`` closed loop
   (:func:`hla_mj.control.fcs.closed_loop_system`), also between the breakpoints
   (the interpolated schedule, ``BETWEEN_FT_S``: reported), print the roots
   and write the file (gains, limits, the design record).

Closed-loop targets (checked and printed; reported, not forced, if a plant misses one)
------------------------------------------------------------------------------------
T1 every closed-loop root stable (Re < 0): unloaded, loaded and slung at every
   breakpoint (0, 22, 44, 72, 100 ft/s) and at hover with position hold;
T2 damping ratio >= 0.5 of every oscillatory vehicle (hull) root: all roots but
   the counterparts of the open loop's payload modes;
T3 no hull root slower than 1/T = 1/60 1/s; loop bandwidths (-3 dB, reference to
   sensor) >= u 0.1, v 0.05, w 0.1, phi 0.15, theta 0.15, psi 0.1 rad/s (position
   hold: north, east, h 0.02 rad/s), with resonance peaks <= 1.3;
T4 the open loop's divergent roots (sway-yaw; the high-speed pitch instability)
   stabilised (part of T1; reported separately);
T5 the slung payload's modes (pendulums, yaw, bounce) not made worse: each
   open-loop payload mode's closed-loop counterpart has a damping ratio >= the
   open-loop one minus 0.005.

Limits (not from the linear model): output limits share the mixer's control
authority among the channels; integrator limits cover every configuration's
trim command at the airspeed with a margin, and stay inside the output
limits so that the proportional-plus-rate signal can always act.
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import hla_mj
from hla_mj import units
from hla_mj.control.controller_file import CHANNELS, LOOP_VARIABLE, MEASUREMENTS, REFERENCES, FCSParams, SensorDef, default_controller_path, load_controller
from hla_mj.control.fcs import FlightControlSystem
from hla_mj.analysis.closed_loop import closed_loop_matrix, closed_loop_system, linear_plant, match_payload_modes, pendulum_fraction
from hla_mj.analysis.trim import trim

FT, DEG = units.FT, units.DEG
CONFIGS = ("unloaded", "loaded", "slung")
#: Schedule breakpoints (the targets are checked at each; the paper's 0, 44 and 100 ft/s among them).
SPEEDS_FT_S = (0.0, 22.0, 44.0, 72.0, 100.0)

#: Nominal closed-loop design: (omega rad/s, zeta) per channel. Attitude loops also have
#: the integrator root at rho * omega.
NOMINAL = {"surge": (0.15, 0.8), "sway": (0.12, 0.8), "heave": (0.25, 0.8),
           "roll": (0.5, 0.7), "pitch": (0.5, 0.7), "yaw": (0.3, 0.7)}
RHO = 0.3
#: Position loop bandwidth as a fraction of the velocity loop's.
POSITION_RATIO = 0.25
#: Design-size steps for the authority check: 3 ft/s, 3 deg.
STEP = np.array([3 * FT] * 3 + [3 * DEG] * 3)
#: Output limits (deg), absolute: (low, high) per channel; surge and heave are the
#: authority of the propeller and rotor collectives less room for the other channels.
OUTPUT_LIMITS_DEG = {"surge": (-10.0, 36.0), "sway": (-10.0, 10.0), "heave": (-2.0, 18.0),
                     "roll": (-5.0, 5.0), "pitch": (-5.0, 5.0), "yaw": (-12.0, 12.0)}
#: Margin of the integrator limits beyond the largest trim command, deg.
INT_MARGIN_DEG = {"surge": 5.0, "sway": 3.0, "heave": 3.0, "roll": 1.5, "pitch": 1.5, "yaw": 3.0}
#: Fraction of the output range the integral term may use at most.
INT_FRACTION = 0.8
POSITION_VELOCITY_LIMIT_FT_S = 5.0

#: Design-size body rate for the authority check of the rate gains: 1 deg/s.
RATE_STEP = 1 * DEG
#: Refinement margins (beyond the targets) and the pull towards the pole placement.
ZETA_DESIGN = 0.6
SIGMA_DESIGN = 1.0 / 40.0
REGULARIZATION = 0.01
RESTARTS = 2
#: Smallest seed gain, as a fraction of the gain without the plant's own derivative.
SEED_FLOOR = 0.25

# target thresholds
#: Bandwidth targets, rad/s: the -3 dB frequency of each loop's reference-to-sensor response.
BANDWIDTH_MIN = {"surge": 0.1, "sway": 0.05, "heave": 0.1, "roll": 0.15, "pitch": 0.15, "yaw": 0.1}
#: Position loops (hover station keeping), rad/s.
POSITION_BANDWIDTH_MIN = 0.02
#: The refinement aims at this multiple of the bandwidth targets.
BANDWIDTH_DESIGN = 1.2
#: Largest resonance peak of each loop's reference-to-sensor response (target; design aim).
PEAK_MAX = 1.3
PEAK_DESIGN = 1.2
#: Frequencies of the refinement's frequency-response penalties, rad/s.
FREQ_GRID = np.logspace(-2.5, 0.5, 48)
ZETA_MIN = 0.5
SLOWEST_HULL_1_S = 1.0 / 60.0
PENDULUM_TOL = 0.005
#: Airspeeds between the breakpoints where the interpolated schedule is checked (reported).
BETWEEN_FT_S = (58.0, 86.0)


# ----------------------------------------------------------------------------- plant
def default_sensors() -> dict:
    """Attitude and rate sensors at the hull c.v., the velocity sensor at the vehicle c.g."""
    return {"attitude": SensorDef(np.zeros(3)), "rate": SensorDef(np.zeros(3)),
            "velocity": SensorDef(None)}


def plants(vehicle=None, speeds=SPEEDS_FT_S, configs=CONFIGS, verbose=True):
    """Trimmed ships and linear plants: {(config, speed_ft_s): (ship, op, LinearPlant)}."""
    out = {}
    probe = FlightControlSystem(make_params({(c, V): {"kp": 0, "kd": 0, "ki": 0, "kx": 0}
                                             for c in CHANNELS for V in speeds},
                                            {(c, V): (-1, 1, -1, 1) for c in CHANNELS for V in speeds},
                                            speeds))
    for cfg in configs:
        ship = hla_mj.Airship(vehicle, cfg)
        for V in speeds:
            t0 = time.perf_counter()
            op = trim(ship, speed=V * FT)
            pl = linear_plant(op, ship, probe)
            out[(cfg, V)] = (ship, op, pl)
            if verbose:
                print(f"  plant {cfg:8s} {V:5.0f} ft/s  trim + linearize {time.perf_counter() - t0:.2f} s",
                      file=sys.stderr)
    return out


_RATE = {"roll": ("p", "phi"), "pitch": ("q", "theta"), "yaw": ("r", "psi")}
_VELS = {"surge": "u", "sway": "v", "heave": "w"}
#: With position hold, the variable of the surge, sway and heave loops is the position
#: (the trims are at heading 0: forward = north, right = east).
_POSITION = {"surge": "north", "sway": "east", "heave": "h"}


def loop_variable(ch: str, position_hold: bool) -> str:
    return _POSITION[ch] if position_hold and ch in _POSITION else LOOP_VARIABLE[ch]


def bandwidth_min(ch: str, position_hold: bool) -> float:
    return POSITION_BANDWIDTH_MIN if position_hold and ch in _POSITION else BANDWIDTH_MIN[ch]


def axis_model(pl, ch: str) -> dict:
    """Single-axis derivatives of a loop from the full linear plant (SI)."""
    st = list(pl.states)
    col = pl.B[:, CHANNELS.index(ch)]
    if ch in _RATE:
        r, x = (st.index(s) for s in _RATE[ch])
        return {"b": float(col[r]), "a_r": float(pl.A[r, r]), "a_x": float(pl.A[r, x])}
    v = st.index(_VELS[ch])
    sgn = -1.0 if ch == "heave" else 1.0          # heave: command accelerates -w
    return {"b": float(sgn * col[v]), "a_v": float(pl.A[v, v])}


def design_model(models: list[dict]) -> dict:
    """One design model for the loadings: ``b`` geometric mean, the ``a`` arithmetic."""
    b = np.array([m["b"] for m in models])
    if np.any(b <= 0):
        raise RuntimeError(f"a control effectiveness is not positive: {b}")
    out = {"b": float(np.exp(np.mean(np.log(b))))}
    for k in models[0]:
        if k != "b":
            out[k] = float(np.mean([m[k] for m in models]))
    return out


def place(ch: str, am: dict, w: float, z: float) -> dict:
    """Gains (SI) placing the single-axis closed-loop poles."""
    b = am["b"]
    if ch in _RATE:
        # s^3 + (b Kd - a_r) s^2 + (b Kp - a_x) s + b Ki = (s^2 + 2 z w s + w^2)(s + rho w)
        c2 = 2 * z * w + RHO * w
        c1 = w * w + 2 * z * RHO * w * w
        c0 = RHO * w ** 3
        # (floors: the plant's own damping or stiffness may already exceed the target; the
        # refinement scales the seed, so no seed gain may be zero)
        return {"kd": max(SEED_FLOOR * c2, c2 + am["a_r"]) / b, "kp": max(SEED_FLOOR * c1, c1 + am["a_x"]) / b,
                "ki": c0 / b, "kx": 0.0}
    # s^2 + (b Kp - a_v) s + b Ki = s^2 + 2 z w s + w^2
    c1 = 2 * z * w
    return {"kp": max(SEED_FLOOR * c1, c1 + am["a_v"]) / b, "ki": w * w / b, "kd": 0.0,
            "kx": POSITION_RATIO * w}


# ----------------------------------------------------------------------------- limits
def limits(P: dict, speeds) -> dict:
    """Output and integrator limits (rad) per speed: {(ch, V): (olo, ohi, ilo, ihi)}."""
    out = {}
    for V in speeds:
        for j, ch in enumerate(CHANNELS):
            olo, ohi = (x * DEG for x in OUTPUT_LIMITS_DEG[ch])
            trims = [P[(cfg, V)][1].commands[j] for cfg in CONFIGS if (cfg, V) in P]
            m = INT_MARGIN_DEG[ch] * DEG
            mid, half = 0.5 * (olo + ohi), 0.5 * (ohi - olo) * INT_FRACTION
            ilo = max(min(min(trims) - m, 0.0), mid - half)
            ihi = min(max(max(trims) + m, 0.0), mid + half)
            out[(ch, V)] = (olo, ohi, ilo, ihi)
    return out


# ----------------------------------------------------------------------------- params
def make_params(gains: dict, lims: dict, speeds, design: dict | None = None) -> FCSParams:
    """:class:`FCSParams` from per-(channel, speed) gains and limits."""
    n = len(speeds)
    T = {k: np.zeros((n, 6)) for k in ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi",
                                       "vlim")}
    for i, V in enumerate(speeds):
        for j, ch in enumerate(CHANNELS):
            g = gains[(ch, V)]
            for k in ("kp", "kd", "ki", "kx"):
                T[k][i, j] = g[k]
            T["out_lo"][i, j], T["out_hi"][i, j], T["int_lo"][i, j], T["int_hi"][i, j] = lims[(ch, V)]
            T["vlim"][i, j] = POSITION_VELOCITY_LIMIT_FT_S * FT if j < 3 else 0.0
    return FCSParams(np.array(speeds) * FT, T["kp"], T["kd"], T["ki"], T["kx"], T["out_lo"], T["out_hi"],
                     T["int_lo"], T["int_hi"], T["vlim"], np.zeros((n, 6, 6)),
                     sensors=default_sensors(),
                     design=design or {})


def seed(P: dict, speeds) -> tuple[dict, dict]:
    """Step 3: pole placement on the single-axis design models. Gains per (channel, speed)."""
    gains, rec = {}, {}
    for V in speeds:
        for j, ch in enumerate(CHANNELS):
            am = design_model([axis_model(P[(cfg, V)][2], ch) for cfg in CONFIGS if (cfg, V) in P])
            w, z = NOMINAL[ch]
            g = place(ch, am, w, z)
            head = _headroom(ch)
            if g["kp"] * STEP[j] > head:          # authority: bisect the bandwidth down
                lo_w, hi_w = 1e-3, w
                for _ in range(40):
                    mid = 0.5 * (lo_w + hi_w)
                    lo_w, hi_w = (lo_w, mid) if place(ch, am, mid, z)["kp"] * STEP[j] > head else (mid, hi_w)
                w = lo_w
                g = place(ch, am, w, z)
            gains[(ch, V)] = g
            rec[(ch, V)] = {"omega_rad_s": w, "zeta": z, **am}
    return gains, rec


def _headroom(ch: str) -> float:
    olo, ohi = OUTPUT_LIMITS_DEG[ch]
    return 0.5 * (ohi - olo) * DEG


#: The refined gains: (channel, gain) pairs, one log-multiplier each.
FREE = [(c, k) for c in CHANNELS for k in (("kp", "ki") if c in _VELS else ("kp", "kd", "ki"))]
FREE_POSITION = [(c, "kx") for c in _VELS]


def _sched(g: dict, V: float) -> dict:
    s = {k: np.array([g[(c, V)][k] for c in CHANNELS]) for k in ("kp", "kd", "ki", "kx")}
    s["crossfeed"] = np.zeros((6, 6))
    return s


def _apply(x: np.ndarray, free, V: float, base: dict) -> dict:
    g = {(c, V): dict(base[(c, V)]) for c in CHANNELS}
    for xi, (c, k) in zip(x, free):
        g[(c, V)][k] *= math.exp(xi)
    return g


class _Condition:
    """One plant of the refinement, with its open-loop payload modes cached."""

    def __init__(self, pl, position_hold: bool):
        self.pl, self.ph = pl, position_hold
        A, _, _, st = pl.select(position_hold)
        self.ol, self.ol_frac = pendulum_fraction(A, st, arm_m=pl.sling_drop)
        self.slung = bool(np.any(np.isfinite(self.ol_frac)))
        var = [loop_variable(c, position_hold) for c in CHANNELS]
        self.refs = [REFERENCES.index(v) for v in var]
        self.meas = [MEASUREMENTS.index(v) for v in var]
        wt = np.array([BANDWIDTH_DESIGN * bandwidth_min(c, position_hold) for c in CHANNELS])
        self.bw_mask = FREQ_GRID[None, :] <= wt[:, None]

    def penalty(self, s: dict) -> float:
        A, st, Br, Cm = closed_loop_matrix(self.pl, s, position_hold=self.ph, full=True)
        lam, V = np.linalg.eig(A)
        z = -lam.real / np.maximum(np.abs(lam), 1e-12)
        J = 0.0
        # frequency responses reference -> sensor of every loop from the modal form
        try:
            W = np.linalg.solve(V, Br[:, self.refs])            # (n, 6)
        except np.linalg.LinAlgError:
            return 1e6
        res = (Cm[self.meas] @ V) * W.T                           # (6, n) residues
        T = np.abs(res @ (1.0 / (1j * FREQ_GRID[None, :] - lam[:, None])))   # (6, m)
        J += 10.0 * float(np.sum(np.maximum(0.0, 0.7071 - T[self.bw_mask]) ** 2))
        J += 10.0 * float(np.sum(np.maximum(0.0, T - PEAK_DESIGN) ** 2))
        hull = np.ones(len(lam), dtype=bool)
        if self.slung:
            _, fr = pendulum_fraction(A, st, eig=(lam, V), arm_m=self.pl.sling_drop)
            for k, i in match_payload_modes(self.ol, self.ol_frac, lam, fr):
                if i < 0:
                    J += 1.0
                    continue
                hull[i] = hull[np.argmin(np.abs(lam - np.conj(lam[i])))] = False
                J += 1e4 * max(0.0, -self.ol[k].real / abs(self.ol[k]) - z[i]) ** 2
        osc = (np.abs(lam.imag) > 1e-6) & hull
        J += 10.0 * np.sum(np.maximum(0.0, ZETA_DESIGN - z[osc]) ** 2)
        J += np.sum(np.maximum(0.0, (SIGMA_DESIGN + lam.real[hull]) / SIGMA_DESIGN) ** 2)
        return float(J)


def refine(P: dict, speeds, base: dict, maxfev: int = 6000, verbose: bool = True,
           x_start: np.ndarray | None = None) -> tuple[dict, dict]:
    """Step 4: refine the gains on the coupled closed loops of all loadings at each airspeed.

    Minimises, over one log-multiplier per gain, the violation of the design
    margins (hull-mode damping >= ZETA_DESIGN, hull roots left of
    -SIGMA_DESIGN, payload-mode damping not below the open loop's) summed
    over the unloaded, loaded and slung plants (and, at hover, with position
    hold), plus an authority penalty and a small pull towards the pole
    placement (Nelder-Mead).
    """
    from scipy.optimize import minimize
    gains = dict(base)
    info = {}
    x_prev = np.zeros(len(FREE)) if x_start is None else np.asarray(x_start, dtype=float)
    for V in sorted(speeds):
        conds = [_Condition(P[(cfg, V)][2], False) for cfg in CONFIGS if (cfg, V) in P]
        free = list(FREE)
        if V == 0.0:
            conds += [_Condition(P[(cfg, V)][2], True) for cfg in CONFIGS if (cfg, V) in P]
            free += FREE_POSITION

        def cost(x):
            g = _apply(x, free, V, gains)
            s = _sched(g, V)
            J = REGULARIZATION * float(np.sum(x ** 2))
            for j, ch in enumerate(CHANNELS):      # authority of the design-size steps
                u = s["kp"][j] * STEP[j] + (s["kd"][j] * RATE_STEP if j >= 3 else 0.0)
                J += 10.0 * max(0.0, u / _headroom(ch) - 1.0) ** 2
            return J + sum(c.penalty(s) for c in conds)

        t0 = time.perf_counter()
        x0 = np.zeros(len(free))
        x0[:len(FREE)] = x_prev             # continuation from the previous airspeed
        J0 = cost(np.zeros(len(free)))
        x, nfev = x0, 0
        for _ in range(RESTARTS):            # Nelder-Mead restarted from its own result
            r = minimize(cost, x, method="Nelder-Mead",
                         options={"maxfev": maxfev // RESTARTS, "xatol": 1e-3, "fatol": 1e-7,
                                  "adaptive": True})
            x, nfev = r.x, nfev + r.nfev
        x_prev = x[:len(FREE)]
        gains.update(_apply(x, free, V, gains))
        info[V] = {"cost_seed": J0, "cost": float(r.fun), "evaluations": int(nfev),
                   "multipliers": {f"{c}.{k}": float(math.exp(xi)) for xi, (c, k) in zip(x, free)}}
        if verbose:
            print(f"  refine {V:5.0f} ft/s: cost {J0:.3g} -> {r.fun:.3g} ({nfev} evaluations, "
                  f"{time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return gains, info


# ----------------------------------------------------------------------------- checks
def zeta(s: complex) -> float:
    return float(-s.real / abs(s)) if abs(s) > 0 else 1.0


def _same_sensors(a: dict, b: dict) -> bool:
    def key(s):
        return (None if s.position_b is None else tuple(np.round(s.position_b, 9)),
                tuple(np.round(s.orientation, 12)))
    return all(key(a[k]) == key(b[k]) for k in ("attitude", "rate", "velocity"))


def check(P: dict, params: FCSParams, speeds, between=(), position_hold_speeds=(0.0,)) -> tuple[bool, list]:
    """Closed-loop roots (``control.interconnect``, :func:`closed_loop_system`) against the targets.

    Returns (all targets met at the design speeds, rows). Rows at the
    ``between`` airspeeds (the interpolated schedule) are reported, not targets.
    """
    rows = []
    fcs = FlightControlSystem(params)
    reuse = _same_sensors(params.sensors, default_sensors())
    cases = [(cfg, V, False, True) for V in speeds for cfg in CONFIGS if (cfg, V) in P]
    cases += [(cfg, V, True, True) for V in position_hold_speeds for cfg in CONFIGS if (cfg, V) in P]
    cases += [(cfg, V, False, False) for V in between for cfg in CONFIGS if (cfg, V) in P]
    for cfg, V, ph, target in cases:
        ship, op, pl = P[(cfg, V)]
        cl = closed_loop_system(op, ship, fcs, position_hold=ph, plant=pl if reuse else None)
        p = cl.poles
        hull = ~cl.is_payload
        t1 = bool(np.all(p.real < 0))
        osc = (p.imag > 1e-6) & hull
        zmin = float(min([zeta(s) for s in p[osc]], default=1.0))
        slow = float(-np.max(p[hull].real))
        ol = cl.open_loop_poles
        unstable = ol[ol.real > 1e-6]
        bwp = {ch: bandwidth(cl.sys, ch, ph) for ch in CHANNELS}
        bw = {ch: v[0] for ch, v in bwp.items()}
        peak = {ch: v[1] for ch, v in bwp.items()}
        t3 = (slow >= SLOWEST_HULL_1_S and all(bw[ch] >= bandwidth_min(ch, ph) for ch in CHANNELS)
              and all(peak[ch] <= PEAK_MAX for ch in CHANNELS))
        pm = cl.payload_modes
        worse = [(a, b) for a, b in pm if b is None or zeta(b) < zeta(a) - PENDULUM_TOL]
        rows.append({"config": cfg, "speed_ft_s": V, "position_hold": ph, "target": target,
                     "poles": p, "pendulum": cl.is_payload, "open_loop_unstable": unstable, "pendulum_modes": pm,
                     "T1": t1, "max_real_1_s": float(np.max(p.real)),
                     "T2": zmin >= ZETA_MIN - 1e-9, "min_hull_zeta": zmin,
                     "T3": t3, "slowest_hull_1_s": slow, "bandwidth": bw, "peak": peak,
                     "T4": t1 if unstable.size else True, "T5": not worse})
    ok = all(all(r[k] for k in ("T1", "T2", "T3", "T4", "T5")) for r in rows if r["target"])
    return ok, rows


def bandwidth(sys, ch: str, position_hold: bool = False) -> tuple[float, float]:
    """-3 dB frequency (rad/s) and resonance peak of a loop's reference-to-sensor response."""
    v = loop_variable(ch, position_hold)
    T = sys[f"m_{v}", f"ref_{v}"]
    w = np.logspace(-3, 1, 500)
    mag = np.abs(np.ravel(T(1j * w)))
    k = np.flatnonzero(mag < 1 / math.sqrt(2))
    return (float(w[k[0]]) if k.size else math.inf), float(mag.max())


def fmt_root(s: complex) -> str:
    if abs(s.imag) < 1e-6:
        return f"({-s.real:.4f})"
    return f"[{zeta(s):.3f}, {abs(s):.3f}]"


def _yn(b: bool) -> str:
    return "met" if b else "NOT MET"


def print_rows(rows) -> None:
    print("Closed-loop roots: (1/T) real, [zeta, omega rad/s] oscillatory; * counterpart of an "
          "open-loop payload mode")
    for r in rows:
        tag = (f"{r['config']} {r['speed_ft_s']:.0f} ft/s" + (", position hold" if r["position_hold"] else "")
               + ("" if r["target"] else " (interpolated schedule; reported, not a target)"))
        roots = [fmt_root(s) + ("*" if pay else "") for s, pay in zip(r["poles"], r["pendulum"])
                 if s.imag >= -1e-6]
        print(f"\n{tag}")
        for i in range(0, len(roots), 7):
            print("   " + "  ".join(roots[i:i + 7]))
        ol_u = ", ".join(fmt_root(s) for s in r["open_loop_unstable"] if s.imag >= -1e-6) or "none"
        print(f"   T1 every root stable (max Re {r['max_real_1_s']:+.4f} 1/s): {_yn(r['T1'])}")
        print(f"   T2 hull-mode damping >= {ZETA_MIN} (min {r['min_hull_zeta']:.3f}): {_yn(r['T2'])}")
        ph = r["position_hold"]
        bws = ", ".join(f"{loop_variable(c, ph)} {r['bandwidth'][c]:.3f}>={bandwidth_min(c, ph):g}"
                        for c in CHANNELS)
        pks = ", ".join(f"{loop_variable(c, ph)} {r['peak'][c]:.2f}" for c in CHANNELS)
        print(f"   T3 slowest hull root 1/T {r['slowest_hull_1_s']:.4f} >= {SLOWEST_HULL_1_S:.4f}; "
              f"bandwidths rad/s {bws}; peaks <= {PEAK_MAX:g}: {pks}: {_yn(r['T3'])}")
        print(f"   T4 open-loop divergences {ol_u} stabilised: {_yn(r['T4'])}")
        if r["pendulum_modes"]:
            pm = ", ".join(f"{fmt_root(a)}->{fmt_root(b) if b is not None else '?'}"
                           for a, b in r["pendulum_modes"])
            print(f"   T5 payload modes not worse (open->closed {pm}): {_yn(r['T5'])}")


# ----------------------------------------------------------------------------- file
def _sample_time_lines(T: float) -> list[str]:
    if T <= 0.0:
        return ["sample_time_s = 0.0            # 0: every physics step"]
    return [f"# A {1.0 / T:g} Hz digital controller: the paper's laws are continuous, and a controller",
            "# sampled every physics step would change with the step (Fig. 8 closed loop moved",
            "# by 1.45 % of its response between a 0.025 and a 0.00625 s step; 0.58 % between",
            "# 0.01 and 0.0025 s: scripts/timestep_study.py). Sampled at its own rate it is",
            "# the same controller at every step (5e-10 at 0.025 against 0.00625 s). 0.05 s is",
            "# a whole number of every step in use (0.01, 0.025, 0.05 s); its hold delay, 25 ms",
            "# on average, is 0.7 deg of phase at 0.5 rad/s, the fastest of the design poles",
            "# below (the loop bandwidths, [design] targets, are 0.05 to 0.37 rad/s), and small",
            "# against every loop's delay margin (hla-mj margins: 0.4 s and more).",
            f"sample_time_s = {T:g}"]


def _vec(x, fmt="{:.7g}"):
    return "[" + ", ".join(fmt.format(float(v)) for v in x) + "]"


def write_toml(path: Path, params: FCSParams, rec: dict, info: dict, rows, vehicle_path: Path,
               speeds, source: str | None = None) -> None:
    """Write the controller file (paper units, unit in every key)."""
    sha = hashlib.sha256(Path(vehicle_path).read_bytes()).hexdigest()[:16]
    stamp = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    src = (f"scripts/design_gains.py: pole placement on single-axis models of the unloaded, loaded "
           f"and slung linearizations at {', '.join(f'{v:g}' for v in speeds)} ft/s, refined on the "
           f"coupled closed loops (vehicle.toml sha256 {sha}, {stamp})") if source is None else \
        source.format(sha=sha, stamp=stamp)
    L = [
        "# Flight control system of the BQR: six loops upstream of the mixer box (the paper's",
        "# Fig. 3 pattern). WRITTEN BY scripts/design_gains.py from the current plant: re-run it",
        "# after a change of vehicle.toml (edits here are overwritten). Read by",
        "# hla_mj.control.fcs.load_controller. Paper units, unit in every key. A scheduled value is one",
        "# number (constant) or one per schedule airspeed (linear interpolation in the measured",
        "# airspeed, held beyond the ends).",
        "#",
        "# Attitude loops (roll phi/p, pitch theta/q, yaw psi/r), commands in deg:",
        "#   y = clip(Kp (ref - att) - Kd rate + I, output_limits);  dI/dt = Ki (ref - att);",
        "#   I clipped to integrator_limits; on reaching either limit the integrator input is",
        "#   removed until it changes sign. I starts at the trim command (no engage transient).",
        "# Velocity loops (surge u, sway v, heave w of the velocity sensor; positive heave is up,",
        "#   so its error is w - w_ref): the same without a rate path; with position_hold the",
        "#   velocity reference gets clip(Kx e_position, +-position_velocity_limit), the position",
        "#   error in the heading frame (forward, right, down).",
        "",
        "[controller]",
        "format_version = 1",
        *_sample_time_lines(params.sample_time),
        "position_hold = false          # hover station keeping (selectable per run)",
        f"schedule_airspeed_ft_s = {_vec(speeds)}",
        f'source = "{src}"',
        "",
        "# Sensors: location in hull body axes (x fwd, y right, z down) from the hull c.v., ft",
        '# ("cg": the vehicle c.g. of the configuration); orientation: roll, pitch, yaw of the',
        "# sensor axes relative to the hull axes, deg. The hull is rigid: attitude and rate read",
        "# the same anywhere on it; the velocity sensor reads v + omega x r at its point.",
    ]
    for name, s in params.sensors.items():
        pos = '"cg"' if s.position_b is None else _vec(np.asarray(s.position_b) / FT)
        L += [f"[sensors.{name}]", f"position_ft = {pos}",
              f"orientation_deg = {_vec(np.asarray(s.orientation) / DEG)}", ""]
    n = len(speeds)
    for j, ch in enumerate(CHANNELS):
        wz = ", ".join(f"{rec[(ch, V)]['omega_rad_s']:.3g}" if (ch, V) in rec else "kept" for V in speeds)
        mult = ", ".join(f"{k.split('.')[1]} x{v:.3g}" for V in speeds if V in info
                         for k, v in info[V]["multipliers"].items() if k.startswith(ch + "."))
        z0 = next(rec[(ch, V)]["zeta"] for V in speeds if (ch, V) in rec)
        kept = [f"{V:g}" for V in speeds if (ch, V) not in rec]
        L.append(f"[loops.{ch}]")
        L.append("enabled = true")
        L.append(f"# seed: poles placed at omega = {wz} rad/s, zeta = {z0:g}"
                 + (f", integrator root at {RHO:g} omega" if j >= 3 else "")
                 + f" (per schedule airspeed); refinement multipliers: {mult}"
                 + (f"; the {', '.join(kept)} ft/s gains kept from the earlier design (--extend)" if kept else ""))
        if j >= 3:
            L.append(f"attitude_gain_deg_per_deg = {_vec(params.kp[:, j])}")
            L.append(f"rate_gain_deg_per_deg_per_s = {_vec(params.kd[:, j])}")
            L.append(f"integral_gain_deg_per_deg_s = {_vec(params.ki[:, j])}")
            if ch == "pitch" and np.any(params.kh[:, j]):      # scripts/design_altitude.py's
                L.append(f"altitude_gain_deg_per_ft = {_vec(params.kh[:, j] * FT / DEG)}")
                L.append(f"altitude_attitude_limit_deg = {_vec(params.vlim[:, j] / DEG)}")
        else:
            c = FT / DEG
            L.append(f"velocity_gain_deg_per_ft_s = {_vec(params.kp[:, j] * c)}")
            L.append(f"integral_gain_deg_per_ft = {_vec(params.ki[:, j] * c)}")
            L.append(f"position_gain_ft_s_per_ft = {_vec(params.kx[:, j])}")
            L.append(f"position_velocity_limit_ft_s = {_vec(params.vlim[:, j] / FT)}")
            if np.any(params.kh[:, j]):                        # scripts/design_altitude.py's
                L.append(f"altitude_gain_ft_s_per_ft = {_vec(params.kh[:, j])}")
        lo = [[params.out_lo[i, j] / DEG, params.out_hi[i, j] / DEG] for i in range(n)]
        il = [[params.int_lo[i, j] / DEG, params.int_hi[i, j] / DEG] for i in range(n)]
        L.append("output_limits_deg = [" + ", ".join(_vec(p) for p in lo) + "]")
        L.append("integrator_limits_deg = [" + ", ".join(_vec(p) for p in il) + "]")
        L.append(f'source = "gains: {src}. Limits: output = a share of the mixer authority '
                 f'(scripts/design_gains.py OUTPUT_LIMITS_DEG); integrator = the trim commands of all '
                 f'loadings at the airspeed +-{INT_MARGIN_DEG[ch]:g} deg, within {INT_FRACTION:g} of the '
                 f'output range"')
        L.append("")
    L += ["[crossfeed]",
          "# <from>_to_<to>_deg_per_deg = one value or one per schedule airspeed: command of channel",
          "# <to> per deg of loop output (from trim) of channel <from>. None by default; for example",
          "# roll_to_yaw_deg_per_deg = [0.0, 0.0, 0.1] for turning flight in cruise.",
          "",
          "[design]",
          "# Record of the design and its check (informative; not used by the controller).",
          'method = "pole placement on single-axis models; Nelder-Mead refinement on the coupled '
          'closed loops of the three loadings"',
          f'vehicle_sha256_16 = "{sha}"',
          f'date = "{stamp}"',
          f'targets = "T1 every root stable; T2 hull-mode damping >= {ZETA_MIN}; T3 slowest hull root '
          f'1/T >= {SLOWEST_HULL_1_S:.4f} 1/s and loop bandwidths >= '
          + ", ".join(f"{LOOP_VARIABLE[c]} {BANDWIDTH_MIN[c]:g}" for c in CHANNELS)
          + f' rad/s (position hold: north, east, h {POSITION_BANDWIDTH_MIN:g} rad/s) with resonance peaks '
          f'<= {PEAK_MAX:g}; T4 open-loop divergences stabilised; T5 payload modes '
          f'damping not below the open loop by more than {PENDULUM_TOL}"']
    for r in rows:
        key = (f"{r['config']}_{r['speed_ft_s']:.0f}_ft_s" + ("_position_hold" if r["position_hold"] else "")
               + ("" if r["target"] else "_interpolated"))
        met = [k for k in ("T1", "T2", "T3", "T4", "T5") if r[k]]
        bw = ", ".join(f"{loop_variable(c, r['position_hold'])} = {min(r['bandwidth'][c], 99.0):.4f}"
                       for c in CHANNELS)
        pk = ", ".join(f"{loop_variable(c, r['position_hold'])} = {r['peak'][c]:.3f}" for c in CHANNELS)
        L.append(f'{key} = {{ max_real_1_s = {r["max_real_1_s"]:.5f}, min_hull_zeta = '
                 f'{r["min_hull_zeta"]:.4f}, slowest_hull_1_s = {r["slowest_hull_1_s"]:.5f}, '
                 f'bandwidth_rad_s = {{ {bw} }}, peak_nd = {{ {pk} }}, met = {json.dumps(met)} }}')
    Path(path).write_text("\n".join(L) + "\n")


# ----------------------------------------------------------------------------- main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="controller file (default beside the vehicle)")
    ap.add_argument("--check", action="store_true", help="only check the existing file against the targets")
    ap.add_argument("--maxfev", type=int, default=6000, help="refinement evaluations per airspeed")
    ap.add_argument("--no-between", action="store_true", help="skip the interpolated-schedule check")
    ap.add_argument("--extend", default=None, metavar="V1,V2,...",
                    help="add schedule breakpoints (ft/s) to the existing file, designing only them")
    args = ap.parse_args(argv)
    if args.extend:
        return extend(args)
    veh = hla_mj.load_vehicle()
    out = args.out or default_controller_path(veh)
    speeds = SPEEDS_FT_S
    between = () if args.no_between else BETWEEN_FT_S
    t0 = time.perf_counter()
    P = plants(veh, tuple(sorted(set(speeds) | set(between))))
    if args.check:
        ok, rows = check(P, load_controller(out), speeds, between)
        print_rows(rows)
        print(f"\nall targets met: {'yes' if ok else 'NO'}   ({time.perf_counter() - t0:.1f} s)")
        return 0 if ok else 1
    lims = limits(P, speeds)
    base, rec = seed(P, speeds)
    gains, info = refine(P, speeds, base, args.maxfev)
    params = make_params(gains, lims, speeds)
    ok, rows = check(P, params, speeds, between)
    print_rows(rows)
    write_toml(out, params, rec, info, rows, veh.path, speeds)
    back = load_controller(out)          # the file as written must reproduce the design
    for k in ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim"):
        if not np.allclose(getattr(back, k), getattr(params, k), rtol=1e-6, atol=1e-12):
            raise RuntimeError(f"controller file round trip: {k} differs")
    print(f"\nwrote {out}")
    print(f"all targets met: {'yes' if ok else 'NO'}   ({time.perf_counter() - t0:.1f} s)")
    return 0 if ok else 1


#: Airspeeds between the breakpoints that --extend adds where the interpolated schedule is checked.
BETWEEN_EXTENDED_FT_S = (110.0, 130.0)


def _design_stamp(params: FCSParams) -> str:
    d = params.design or {}
    return f"vehicle.toml sha256 {d.get('vehicle_sha256_16', '?')}, {d.get('date', '?')}"


def extend(args) -> int:
    """``--extend``: design new breakpoints by steps 1-4, keep the existing ones unchanged."""
    veh = hla_mj.load_vehicle()
    out = args.out or default_controller_path(veh)
    old = load_controller(default_controller_path(veh) if args.out is None or not Path(args.out).exists()
                          else args.out)
    old_speeds = tuple(float(v) for v in np.round(old.airspeed / FT, 9))
    new = tuple(sorted(float(x) for x in args.extend.split(",") if float(x) not in old_speeds))
    if not new:
        raise SystemExit("--extend: no new breakpoint")
    speeds = tuple(sorted(old_speeds + new))
    between = () if args.no_between else BETWEEN_FT_S + BETWEEN_EXTENDED_FT_S
    t0 = time.perf_counter()
    P = plants(veh, tuple(sorted(set(speeds) | set(between))))
    lims = limits(P, new)
    gains = {}
    for i, V in enumerate(old_speeds):
        for j, ch in enumerate(CHANNELS):
            gains[(ch, V)] = {k: float(getattr(old, k)[i, j]) for k in ("kp", "kd", "ki", "kx")}
            lims[(ch, V)] = tuple(float(getattr(old, k)[i, j]) for k in ("out_lo", "out_hi", "int_lo", "int_hi"))
    base, rec = seed(P, new)
    # continuation from the last existing breakpoint: its gains relative to the new seed
    last = max(v for v in old_speeds if v < new[0])
    x0 = np.array([math.log(max(gains[(c, last)][k], 1e-12) / max(base[(c, new[0])][k], 1e-12))
                   for c, k in FREE])
    x0 = np.clip(x0, -3.0, 3.0)
    g_new, info = refine(P, new, base, args.maxfev, x_start=x0)
    gains.update({key: val for key, val in g_new.items() if key[1] in new})
    params = make_params(gains, lims, speeds).with_changes(sample_time=old.sample_time,
                                                           position_hold=old.position_hold)
    for i, V in enumerate(speeds):          # the kept breakpoints: exactly as they were
        if V in old_speeds:
            k = old_speeds.index(V)
            for name in ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim"):
                getattr(params, name)[i] = getattr(old, name)[k]
    ok, rows = check(P, params, speeds, between)
    print_rows(rows)
    src = (f"scripts/design_gains.py: pole placement on single-axis models of the unloaded, loaded and slung "
           f"linearizations, refined on the coupled closed loops; {', '.join(f'{v:g}' for v in old_speeds)} "
           f"ft/s as designed before ({_design_stamp(old)}), {', '.join(f'{v:g}' for v in new)} ft/s added "
           f"by --extend (vehicle.toml sha256 {{sha}}, {{stamp}})")
    write_toml(out, params, rec, info, rows, veh.path, speeds, source=src)
    back = load_controller(out)
    for k in ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim"):
        if not np.allclose(getattr(back, k), getattr(params, k), rtol=1e-6, atol=1e-12):
            raise RuntimeError(f"controller file round trip: {k} differs")
    print(f"\nwrote {out} (breakpoints {', '.join(f'{v:g}' for v in speeds)} ft/s; new: "
          f"{', '.join(f'{v:g}' for v in new)})")
    print(f"all targets met: {'yes' if ok else 'NO'}   ({time.perf_counter() - t0:.1f} s)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
