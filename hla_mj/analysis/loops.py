"""Loop margins of the flight control system, and the closed loop over the speed envelope.

Loop margins
------------
Each of the six loops is broken, one at a time, at its output (the command
of its channel into the mixer, ``cmd_<channel>``) with the other five
closed. The loop transfer function seen there is

    L_j(s) = -(K P)_jj  with the other loops closed,

the return ratio of the broken loop (negative-feedback convention: the
closed loop is stable when ``1 + L_j`` has its zeros in the left half
plane, and the zeros of ``1 + L_j`` are the closed-loop roots). Its gain
and phase margins, the phase and gain crossover frequencies and the
stability margin (the smallest distance of the Nyquist plot to -1) are
python-control's :func:`control.stability_margins` (numerical method, on
the frequency response over :data:`OMEGA_RAD_S`); the delay margin is the
smallest pure delay that destabilises: at each gain crossover, the phase
lag that brings ``L`` to -180 deg over the crossover frequency.

Every crossing is kept: a loop can have a gain-reduction margin (the loop
goes unstable if its gain drops, a negative dB value) besides the usual
gain-increase margin. The smallest of each is reported.

The controller runs at 20 Hz (``sample_time_s`` of ``controller.toml``);
its zero-order hold delays the command by half a sample on average, which
the delay margin should exceed with room to spare (reported beside it).

The closed loop over the envelope
---------------------------------
:func:`closed_loop_sweep` trims, closes the loops and computes the roots
and (optionally) the margins at each speed of one configuration;
:func:`envelope_check` does this over every configuration and names every
condition that misses a target (stability, gain margin, phase margin).
A speed beyond the schedule's breakpoints is flagged (the gains are held at
the end value there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from hla_mj.analysis.closed_loop import schedule_note
from hla_mj.control.controller_file import CHANNELS, FCSParams
from hla_mj.control.fcs import NM, FlightControlSystem, controller_matrices

__all__ = ["OMEGA_RAD_S", "LoopMargin", "loop_transfer", "loop_margins", "margins_table",
           "schedule_note", "MarginsAnalysis", "margins_analysis", "ClosedLoopSweep",
           "closed_loop_sweep", "envelope_check", "GM_MIN_DB", "PM_MIN_DEG"]

#: Frequencies of the numerical margin computation, rad/s (the loops cross over
#: between ~0.01 and ~3 rad/s; the payload pendulum is near 1.4 rad/s): 80 a decade, which
#: python-control interpolates (a spline) to find the crossings.
OMEGA_RAD_S = np.logspace(-4, 2, 480)
#: Margin targets of the envelope check (classical: 6 dB, 45 deg).
GM_MIN_DB = 6.0
PM_MIN_DEG = 45.0


@dataclass
class LoopMargin:
    """Margins of one loop broken at its output (the others closed).

    Attributes
    ----------
    channel : str
    gain_margin_db : float
        Smallest gain increase that destabilises, dB (inf: none).
    gain_reduction_margin_db : float
        Smallest gain decrease that destabilises, dB (negative; -inf: none).
    phase_crossover_rad_s : float
        Frequency of ``gain_margin_db`` (NaN: none).
    phase_margin_deg : float
        Smallest phase change, lag or lead, that destabilises, deg (inf: no gain
        crossover): the smallest ``|PM|`` over every gain crossover, python-control's
        ``PM = arg L + 180 deg`` in [-180, 180). With the closed loop stable and a loop
        that crosses 0 dB several times (or has right-half-plane poles), a negative
        ``PM`` is a crossing above the real axis, a lead margin; ``phase_margins_deg``
        keeps each signed value.
    gain_crossover_rad_s : float
        Frequency of ``phase_margin_deg`` (NaN: none).
    delay_margin_s : float
        Smallest pure delay that destabilises, s: over every gain crossover, the phase
        lag that brings ``L`` to -180 deg (``PM`` modulo 360 deg) over ``w_gc`` (inf: none).
    stability_margin_nd : float
        Smallest distance of the Nyquist plot to -1 (1/peak sensitivity).
    stability_margin_rad_s : float
    unstable_loop_poles : int
        Right-half-plane poles of ``L`` itself (the other loops closed, this one
        open): with any, the margins alone do not show stability (Nyquist).
    crossings_db : list of float
        Every gain-margin crossing, dB.
    phase_margins_deg : list of float
        python-control's signed phase margin at every gain crossover, deg.
    """
    channel: str
    gain_margin_db: float
    gain_reduction_margin_db: float
    phase_crossover_rad_s: float
    phase_margin_deg: float
    gain_crossover_rad_s: float
    delay_margin_s: float
    stability_margin_nd: float
    stability_margin_rad_s: float
    unstable_loop_poles: int
    crossings_db: list = field(default_factory=list)
    phase_margins_deg: list = field(default_factory=list)

    def meets(self, gm_min_db: float = GM_MIN_DB, pm_min_deg: float = PM_MIN_DEG) -> list[str]:
        """The targets this loop misses (empty: all met)."""
        miss = []
        if not (self.gain_margin_db >= gm_min_db and self.gain_reduction_margin_db <= -gm_min_db):
            miss.append(f"gain margin {self.gain_margin_db:+.1f}/{self.gain_reduction_margin_db:+.1f} dB "
                        f"< {gm_min_db:g} dB")
        if not abs(self.phase_margin_deg) >= pm_min_deg:
            miss.append(f"phase margin {self.phase_margin_deg:.1f} deg < {pm_min_deg:g} deg")
        return miss

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d["crossings_db"] = [float(x) for x in self.crossings_db]
        d["phase_margins_deg"] = [float(x) for x in self.phase_margins_deg]
        return d


def loop_transfer(cl, fcs: FlightControlSystem, channel: str):
    """``L_j`` of one loop broken at its output, the others closed (``control.StateSpace``, SI: rad/rad).

    Parameters
    ----------
    cl : ClosedLoop
        From :func:`hla_mj.analysis.closed_loop.closed_loop_system` (its plant is used).
    fcs : FlightControlSystem
        The controller it was built with.
    channel : str
        One of :data:`hla_mj.control.controller_file.CHANNELS`.
    """
    import control
    if channel not in CHANNELS:
        raise ValueError(f"channel: {channel!r} is not one of {list(CHANNELS)}")
    j = CHANNELS.index(channel)
    ph = fcs.params.position_hold
    ah = fcs.params.altitude_hold
    A, B, C, _ = cl.plant.select(ph, ah)
    en = np.asarray(fcs.params.enabled, dtype=bool)
    Ak, Bk, Ck, Dk = controller_matrices(fcs.params.at(cl.plant.airspeed), en, ph, cl.plant.psi0, ah)
    Bc, Bm, Dm = B[:, :6], Bk[:, :NM], Dk[:, :NM]
    M = np.eye(6)
    M[j, j] = 0.0                     # channel j's command is the injected signal
    Acl = np.block([[A + Bc @ M @ Dm @ C, Bc @ M @ Ck], [Bm @ C, Ak]])
    Bcl = np.concatenate([Bc[:, j], np.zeros(Ak.shape[0])])[:, None]
    Ccl = np.concatenate([Dm[j] @ C, Ck[j]])[None, :]
    # the loop closes as u_j = z (positive feedback): the return ratio is -z/u_j
    return control.ss(Acl, Bcl, -Ccl, np.zeros((1, 1)), inputs=[f"cmd_{channel}"],
                      outputs=[f"loop_{channel}"], name=f"L_{channel}")


def _freqresp(L, omega: np.ndarray) -> np.ndarray:
    """``L(j omega)`` of a SISO state-space system from its modal form (one eigendecomposition)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (L.A, L.B, L.C, L.D))
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e10:                 # defective: fall back to a solve per frequency
        return np.ravel(L(1j * omega))
    r = (C @ V).ravel() * np.linalg.solve(V, B).ravel()
    return (1.0 / (1j * omega[:, None] - lam[None, :])) @ r + D[0, 0]


def _margin_of(channel: str, L, omega: np.ndarray) -> LoopMargin:
    import warnings

    import control
    H = _freqresp(L, omega)
    frd = control.frd(H, omega)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _, wpc, wgc, _ = control.stability_margins(frd, returnall=True, method="frd")
    gm, pm = np.atleast_1d(gm), np.atleast_1d(pm)
    wpc, wgc = np.atleast_1d(wpc), np.atleast_1d(wgc)
    with np.errstate(divide="ignore"):
        gdb = 20.0 * np.log10(gm) if gm.size else np.array([])
    up = gdb[gdb > 0] if gdb.size else gdb
    dn = gdb[gdb < 0] if gdb.size else gdb
    gm_db = float(up.min()) if up.size else math.inf
    gr_db = float(dn.max()) if dn.size else -math.inf
    wpc_up = float(wpc[gdb > 0][np.argmin(up)]) if up.size else math.nan
    if pm.size:
        k = int(np.argmin(np.abs(pm)))
        pm_deg, w_gc = float(abs(pm[k])), float(wgc[k])
        lag = np.remainder(pm, 360.0)          # the added phase lag that reaches -180 deg
        delay = float(np.min(np.radians(lag) / np.maximum(wgc, 1e-300)))
    else:
        pm_deg, w_gc, delay = math.inf, math.nan, math.inf
    # the smallest distance over the whole grid (its local minima, ``sm``, miss the limit at
    # high frequency, where L -> 0 and the distance -> 1)
    k = int(np.argmin(np.abs(H + 1.0)))
    s_nd, w_s = float(np.abs(H[k] + 1.0)), float(omega[k])
    n_rhp = int(np.sum(np.linalg.eigvals(L.A).real > 1e-9))
    return LoopMargin(channel, gm_db, gr_db, wpc_up, pm_deg, w_gc, delay, s_nd, w_s, n_rhp,
                      [float(x) for x in gdb], [float(x) for x in pm])


def loop_margins(cl, fcs: FlightControlSystem, omega: np.ndarray | None = None) -> list[LoopMargin]:
    """Margins of each enabled loop broken at its output (the others closed).

    Parameters
    ----------
    cl : ClosedLoop
    fcs : FlightControlSystem
    omega : array, optional
        Frequencies of the numerical computation, rad/s (default :data:`OMEGA_RAD_S`).
    """
    om = OMEGA_RAD_S if omega is None else np.asarray(omega, dtype=float)
    en = np.asarray(fcs.params.enabled, dtype=bool)
    return [_margin_of(ch, loop_transfer(cl, fcs, ch), om) for j, ch in enumerate(CHANNELS) if en[j]]


def _f(x: float, fmt: str) -> str:
    w = int(fmt.split(".")[0] or 0)
    return "-".rjust(w) if not math.isfinite(x) else format(x, fmt)


def margins_table(margins: Sequence[LoopMargin], hold_delay_s: float | None = None) -> str:
    """The margins as a text table (one row a loop)."""
    head = (f"{'loop':7} {'GM dB':>7} {'at rad/s':>9} {'GM- dB':>7} {'PM deg':>7} {'at rad/s':>9} "
            f"{'delay s':>8} {'s.m.':>5} {'RHP':>3}")
    rows = [head, "-" * len(head)]
    for m in margins:
        rows.append(f"{m.channel:7} {_f(m.gain_margin_db, '7.1f')} {_f(m.phase_crossover_rad_s, '9.3f')} "
                    f"{_f(m.gain_reduction_margin_db, '7.1f')} {_f(m.phase_margin_deg, '7.1f')} "
                    f"{_f(m.gain_crossover_rad_s, '9.3f')} {_f(m.delay_margin_s, '8.2f')} "
                    f"{m.stability_margin_nd:5.2f} {m.unstable_loop_poles:3d}")
    rows.append("GM: gain increase margin at the phase crossover; GM-: gain reduction margin; PM: the "
                "smallest phase change (lag or lead) at a gain crossover; delay: the smallest added delay "
                "that destabilises; s.m.: distance of the Nyquist plot to -1; RHP: right-half-plane poles "
                "of the broken loop (the others closed)")
    if hold_delay_s is not None:
        rows.append(f"the 20 Hz controller's zero-order hold adds {hold_delay_s:.3f} s of delay on average "
                    "(half a sample)")
    return "\n".join(rows)


@dataclass
class MarginsAnalysis:
    """The loop margins at one trimmed condition."""
    config: str
    speed_ft_s: float
    stable: bool
    max_real_1_s: float
    margins: list
    controller_file: str
    position_hold: bool
    sample_time_s: float
    schedule_note: str | None

    def as_dict(self) -> dict:
        return {"config": self.config, "speed_ft_s": self.speed_ft_s, "closed_loop_stable": self.stable,
                "max_real_1_s": self.max_real_1_s, "controller_file": self.controller_file,
                "position_hold": self.position_hold, "sample_time_s": self.sample_time_s,
                "hold_delay_s": 0.5 * self.sample_time_s, "schedule_note": self.schedule_note,
                "broken_at": "loop output (cmd_<channel>), the other loops closed",
                "loops": [m.as_dict() for m in self.margins]}

    def table(self) -> str:
        head = (f"config: {self.config}  speed_ft_s: {self.speed_ft_s:g}  closed loop "
                f"{'stable' if self.stable else 'UNSTABLE'} (max Re {self.max_real_1_s:+.4f} 1/s)"
                + ("  position hold" if self.position_hold else ""))
        note = f"\nnote: {self.schedule_note}" if self.schedule_note else ""
        return head + note + "\n" + margins_table(self.margins, 0.5 * self.sample_time_s or None)


def _fcs_for(ship, controller, position_hold):
    return FlightControlSystem(controller, ship=ship, position_hold=position_hold)


def margins_analysis(config: str = "unloaded", speed_ft_s: float = 44.0, *, vehicle=None,
                     controller: FCSParams | str | None = None, position_hold: bool | None = None,
                     check_limits: bool = False, **trim_kw) -> MarginsAnalysis:
    """Trim, close the loops and compute each loop's margins (``hla-mj margins``)."""
    from hla_mj.analysis.closed_loop import closed_loop_system
    from hla_mj.analysis.trim import trimmed
    with trimmed(config, speed_ft_s, vehicle=vehicle, check_limits=check_limits, **trim_kw) as (ship, op):
        fcs = _fcs_for(ship, controller, position_hold)
        cl = closed_loop_system(op, ship, fcs)
        ms = loop_margins(cl, fcs)
        return MarginsAnalysis(config, float(speed_ft_s), cl.stable, float(np.max(cl.poles.real)), ms,
                               str(fcs.params.source.get("file", "")), fcs.params.position_hold,
                               float(fcs.params.sample_time), schedule_note(fcs.params, cl.plant.airspeed))


# ----------------------------------------------------------------------------- envelope
@dataclass
class ClosedLoopSweep:
    """Closed-loop roots (and margins) against trimmed axial speed, one configuration."""
    config: str
    speeds_ft_s: np.ndarray
    rows: list               #: per speed: dict (see :meth:`as_dict`), or None where the trim failed
    failures: dict           #: speed -> message
    controller_file: str
    position_hold: bool

    def as_dict(self) -> dict:
        return {"config": self.config, "closed_loop": True, "speeds_ft_s": self.speeds_ft_s.tolist(),
                "controller_file": self.controller_file, "position_hold": self.position_hold,
                "points": self.rows, "failures": {str(k): v for k, v in self.failures.items()}}


def closed_loop_sweep(speeds_ft_s: Sequence[float] = tuple(range(0, 141, 10)), config: str = "unloaded", *,
                      vehicle=None, controller: FCSParams | str | None = None,
                      position_hold: bool | None = None, margins: bool = True,
                      progress: bool | None = None) -> ClosedLoopSweep:
    """Trim, close the loops and take the roots (and each loop's margins) at each speed.

    Trims are without the control-limit check (a point beyond a limit is
    flagged, not dropped), as for the open-loop sweep. Each row: ``speed_ft_s``,
    ``stable``, ``max_real_1_s``, ``roots`` (:func:`~hla_mj.analysis.closed_loop.root_table`),
    ``beyond_control_limits``, ``schedule_note`` (gains held beyond the schedule's
    ends), ``loops`` (margins, with ``margins``).
    """
    from hla_mj.analysis.closed_loop import closed_loop_system
    from hla_mj.analysis.sweep import trims_along
    speeds = np.asarray(list(speeds_ft_s), dtype=float)
    rows, fails = [], {}
    fcs = None
    for V, ship, op, err in trims_along(speeds, config, vehicle=vehicle, progress=progress, label="closed loop"):
        if fcs is None:
            fcs = _fcs_for(ship, controller, position_hold)
        if op is None:
            fails[V] = err
            rows.append(None)
            continue
        cl = closed_loop_system(op, ship, fcs)
        row = {"speed_ft_s": V, "stable": cl.stable, "max_real_1_s": float(np.max(cl.poles.real)),
               "beyond_control_limits": bool(np.min(op.limit_margin) < 0.0),
               "schedule_note": schedule_note(fcs.params, cl.plant.airspeed),
               "roots": cl.roots}
        if margins:
            row["loops"] = [m.as_dict() for m in loop_margins(cl, fcs)]
        rows.append(row)
    return ClosedLoopSweep(config, speeds, rows, fails, str(fcs.params.source.get("file", "")) if fcs else "",
                           bool(fcs.params.position_hold) if fcs else False)


def envelope_check(configs: Sequence[str] = ("unloaded", "loaded", "slung"),
                   speeds_ft_s: Sequence[float] = tuple(range(0, 141, 10)), *, vehicle=None,
                   controller: FCSParams | str | None = None, gm_min_db: float = GM_MIN_DB,
                   pm_min_deg: float = PM_MIN_DEG, progress: bool | None = None) -> dict:
    """The closed loop over the envelope: stable, and each loop's margins, at every point.

    Returns
    -------
    dict
        ``sweeps`` (config -> :meth:`ClosedLoopSweep.as_dict`), ``exceptions``
        (one entry per condition and loop that misses a target, with the
        reason), ``max_real_1_s`` (config -> per-speed list), ``all_met``.
    """
    out = {"gm_min_db": gm_min_db, "pm_min_deg": pm_min_deg, "sweeps": {}, "exceptions": [],
           "max_real_1_s": {}}
    for cfg in configs:
        sw = closed_loop_sweep(speeds_ft_s, cfg, vehicle=vehicle, controller=controller, progress=progress)
        out["sweeps"][cfg] = sw.as_dict()
        out["max_real_1_s"][cfg] = [None if r is None else r["max_real_1_s"] for r in sw.rows]
        for V, msg in sw.failures.items():
            out["exceptions"].append({"config": cfg, "speed_ft_s": V, "loop": None, "reason": f"no trim: {msg}"})
        for r in sw.rows:
            if r is None:
                continue
            if not r["stable"]:
                out["exceptions"].append({"config": cfg, "speed_ft_s": r["speed_ft_s"], "loop": None,
                                          "reason": f"closed loop unstable (max Re {r['max_real_1_s']:+.4f} 1/s)"})
            for d in r.get("loops", []):
                m = LoopMargin(**d)
                for miss in m.meets(gm_min_db, pm_min_deg):
                    out["exceptions"].append({"config": cfg, "speed_ft_s": r["speed_ft_s"],
                                              "loop": m.channel, "reason": miss})
    out["all_met"] = not out["exceptions"]
    return out
