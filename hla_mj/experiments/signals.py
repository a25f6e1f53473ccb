"""Input signals of an experiment: a time signal added to one ``ctrl`` channel's trim
value (steps, pulses, ramps, doublets, sines, one-minus-cosine), and the channel names
they accept.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hla_mj.core import units
from hla_mj.core.validation import ParameterError
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES
from hla_mj.vehicle.mjcf import CTRL_NAMES

__all__ = ["SIGNAL_TYPES", "InputSchedule", "Signal", "resolve_channel"]

SIGNAL_TYPES = ("step", "pulse", "ramp", "doublet", "sine", "one_minus_cosine")


def resolve_channel(name: str, path: str = "channel") -> int:
    """Index in ``data.ctrl`` of a channel name.

    Accepts the full names of :data:`hla_mj.vehicle.mjcf.CTRL_NAMES`, a command
    (``"surge"`` = ``"cmd_surge"``) or a control (``"lpu1_rotor_collective"``
    = ``"ctl_lpu1_rotor_collective"``).
    """
    if not isinstance(name, str):
        raise ParameterError(f"{path}: expected a channel name, got {name!r}")
    for cand in (name, f"cmd_{name}", f"ctl_{name}"):
        if cand in CTRL_NAMES:
            return CTRL_NAMES.index(cand)
    raise ParameterError(f"{path}: {name!r} is not a ctrl channel; one of {list(COMMANDS)}, "
                         f"{list(CONTROL_NAMES)} or {[c for c in CTRL_NAMES if c.startswith('gust')]}")


def _is_gust_channel(i: int) -> bool:
    return CTRL_NAMES[i].startswith("gust_")


def _is_speed_channel(i: int) -> bool:
    """A rotor's or propeller's speed channel (rad/s; amplitudes in rpm in files)."""
    return CTRL_NAMES[i].endswith("_speed")


@dataclass
class Signal:
    """A time signal added to one ``ctrl`` channel's trim value (SI).

    Parameters
    ----------
    type : {"step", "pulse", "ramp", "doublet", "sine", "one_minus_cosine"}
        ``step``: ``amplitude`` from ``start`` on. ``pulse``: ``amplitude``
        for ``duration``. ``ramp``: linear from 0 to ``amplitude`` over
        ``duration``, then held. ``doublet``: ``+amplitude`` for ``width``,
        ``-amplitude`` for ``width``. ``sine``: ``amplitude sin(2 pi
        frequency (t - start))`` for ``duration``. ``one_minus_cosine``:
        ``amplitude/2 (1 - cos(2 pi (t - start)/duration))`` for ``duration``.
    channel : str
        See :func:`resolve_channel`.
    amplitude : float
        rad for commands and controls, m/s for the gust channels, rad/s for the rotor and
        propeller speed channels (``amplitude_rpm`` in files).
    start, duration, width : float
        s.
    frequency : float
        Hz (sine).
    """
    type: str
    channel: str
    amplitude: float
    start: float = 0.0
    duration: float = math.inf
    width: float = 1.0
    frequency: float = 0.1

    def __post_init__(self):
        if self.type not in SIGNAL_TYPES:
            raise ParameterError(f"type: {self.type!r} is not one of {list(SIGNAL_TYPES)}")
        self.index = resolve_channel(self.channel)
        if self.type in ("pulse", "ramp", "one_minus_cosine") and not math.isfinite(self.duration):
            raise ParameterError(f"duration: a {self.type} needs a finite duration")
        if self.type in ("pulse", "ramp", "one_minus_cosine", "sine") and not self.duration > 0:
            raise ParameterError(f"duration: must be > 0 s, got {self.duration!r}")
        if self.type == "doublet" and not self.width > 0:
            raise ParameterError(f"width: must be > 0 s, got {self.width!r}")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Values at times ``t`` (array, s)."""
        t = np.asarray(t, dtype=float)
        s = t - self.start
        A = self.amplitude
        on = s >= 0.0
        if self.type == "step":
            return np.where(on, A, 0.0)
        if self.type == "pulse":
            return np.where(on & (s < self.duration), A, 0.0)
        if self.type == "ramp":
            return A * np.clip(s / self.duration, 0.0, 1.0)
        if self.type == "doublet":
            return np.where(on & (s < self.width), A, np.where((s >= self.width) & (s < 2 * self.width), -A, 0.0))
        if self.type == "sine":
            return np.where(on & (s < self.duration), A * np.sin(2 * np.pi * self.frequency * s), 0.0)
        x = s / self.duration
        return np.where((x >= 0) & (x <= 1), 0.5 * A * (1 - np.cos(2 * np.pi * x)), 0.0)

    def describe(self) -> dict:
        gust = _is_gust_channel(self.index)
        d = {"type": self.type, "channel": CTRL_NAMES[self.index], "start_s": self.start}
        if _is_speed_channel(self.index):
            d["amplitude_rpm"] = self.amplitude / units.RPM
        else:
            d["amplitude_ft_s" if gust else "amplitude_deg"] = self.amplitude / (units.FT if gust else units.DEG)
        if math.isfinite(self.duration):
            d["duration_s"] = self.duration
        if self.type == "doublet":
            d["width_s"] = self.width
        if self.type == "sine":
            d["frequency_hz"] = self.frequency
        return d


class InputSchedule:
    """The per-step ``ctrl`` of a run, computed a block of steps at a time (so that a
    run's memory does not grow with its duration).

    Step ``k``'s row is the trim ``ctrl`` plus every signal sampled at mid-step,
    ``(k + 0.5) dt`` (the hold's second-order approximation: MuJoCo holds ``ctrl`` over
    the step). ``pilot`` is the first six (command) columns less the trim's commands,
    what a flight control system reads as the pilot's input.

    Parameters
    ----------
    base : ndarray, shape (nu,)
        The trim ``ctrl``.
    signals : sequence of Signal
    dt : float
        s.
    n_steps : int
    ref_cmd : ndarray, shape (6,)
        The trim's commands (subtracted for ``pilot``).
    block : int
        Steps per block.
    """

    def __init__(self, base, signals, dt: float, n_steps: int, ref_cmd, block: int = 4096):
        self.base = np.array(base, dtype=float)
        self.signals = list(signals)
        self.dt, self.n_steps, self.block = float(dt), int(n_steps), max(1, int(block))
        self.ref_cmd = np.array(ref_cmd, dtype=float)[0:6]

    @property
    def nbytes(self) -> int:
        """Bytes one block holds (ctrl and pilot)."""
        return self.block * (self.base.size + 6) * 8

    def rows(self, k0: int) -> tuple[np.ndarray, np.ndarray]:
        """``(ctrl, pilot)`` of steps ``k0`` to ``k0 + block`` (fewer at the end)."""
        k1 = min(self.n_steps, k0 + self.block)
        t_mid = (np.arange(k0, k1) + 0.5) * self.dt
        ctrl = np.tile(self.base, (k1 - k0, 1))
        for s in self.signals:
            ctrl[:, s.index] += s(t_mid)
        return ctrl, ctrl[:, 0:6] - self.ref_cmd
