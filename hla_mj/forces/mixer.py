"""The mixer box: six acceleration commands to the 16 active LPU controls.

As in the paper (Sec. II, Control Mixing), each command links a set of the
16 active controls (per LPU: rotor collective, rotor lateral cyclic, rotor
longitudinal cyclic, propeller collective):

==========  ===========================================================
command     linked controls (positive command -> positive acceleration)
==========  ===========================================================
surge       all propeller collectives, plus rotor longitudinal cyclics
            (forward tilt) times the longitudinal crossfeed ratio
sway        all rotor lateral cyclics (tilt right), nothing else
heave       all rotor collectives. Positive heave raises the collectives
            (upward acceleration, -z); the other five follow +axis
roll        side-to-side differential rotor collectives (left up for +p)
pitch       fore-and-aft differential rotor collectives (front up for +q)
yaw         side-to-side differential propeller collectives (left up for
            +r, nose right) plus differential rotor longitudinal cyclics
==========  ===========================================================

LPU numbering: 1 front-right, 2 front-left, 3 rear-left, 4 rear-right.
Control index ``4 * (lpu - 1) + k`` with k = 0 rotor collective, 1 lateral
cyclic, 2 longitudinal cyclic, 3 propeller collective. All angles in rad.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.compiled import cached_record, jit, jit_batch, params_dtype
from hla_mj.core.validation import get_float

__all__ = ["COMMANDS", "CONTROL_KINDS", "CONTROL_NAMES", "FIN_CONTROL_NAMES", "SPEED_CONTROL_NAMES",
           "ALL_CONTROL_NAMES", "MixerParams", "MIXER", "mixer_record", "mix_at", "mix_extra_at", "mix",
           "mixing_matrix"]

COMMANDS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
CONTROL_KINDS = ("rotor_collective", "rotor_lateral_cyclic", "rotor_longitudinal_cyclic",
                 "propeller_collective")
CONTROL_NAMES = tuple(f"lpu{i + 1}_{k}" for i in range(4) for k in CONTROL_KINDS)
#: The paper's other 11 control points (issue 27), direct controls after the gust channels
#: of ``ctrl``: the three fin commands (rad; hla_mj.forces.tail.flap_incidence_at) and each
#: LPU's rotor and propeller speed above its rated speed (rad/s;
#: hla_mj.forces.rotor.rotor_loads_at_speed). 0 is today's vehicle (fins at zero, rated rpm).
FIN_CONTROL_NAMES = ("fin_elevator", "fin_rudder", "fin_aileron")
SPEED_CONTROL_NAMES = tuple(f"lpu{i + 1}_{k}_speed" for k in ("rotor", "propeller") for i in range(4))
#: All 27 control points: the 16 the mixer drives, then the fins and the speeds.
ALL_CONTROL_NAMES = CONTROL_NAMES + FIN_CONTROL_NAMES + SPEED_CONTROL_NAMES

# Geometry signs of the four LPUs: front (+1) / rear (-1), right (+1) / left (-1).
_FRONT = np.array([1.0, 1.0, -1.0, -1.0])
_RIGHT = np.array([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class MixerParams:
    """Mixer gains and control limits (SI: rad).

    Attributes
    ----------
    matrix : ndarray (16, 6)
        Control deflection per unit command, rad/rad.
    lower, upper : ndarray (16,)
        Control limits, rad.
    longitudinal_crossfeed : float
        Rotor longitudinal cyclic per unit propeller collective in surge.
    active : ndarray (16,)
        1 for each of the 16 LPU controls the commands drive (the file's
        ``[mixer] controls``, default all), 0 for one left to its direct input.
    extra_matrix : ndarray (11, 6)
        The other control points (:data:`FIN_CONTROL_NAMES`, rad, then
        :data:`SPEED_CONTROL_NAMES`, rad/s) per unit command: the fins from
        ``fin_pitch_gain``, ``fin_yaw_gain``, ``fin_roll_gain`` (elevator, rudder, aileron
        per rad of pitch, yaw, roll command, with the signs that accelerate the same way),
        the rotor speeds from ``rotor_speed_heave_gain_rpm_per_deg`` (rpm per deg of heave
        command, converted to rad/s per rad); all 0 by default (the example's
        16-control mixer).
    """
    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    longitudinal_crossfeed: float
    yaw_cyclic_ratio: float
    gains: tuple  # (surge, sway, heave, roll, pitch, yaw) channel gains
    active: np.ndarray = None
    extra_matrix: np.ndarray = None

    def __post_init__(self):
        if self.active is None:
            object.__setattr__(self, "active", np.ones(16))
        if self.extra_matrix is None:
            object.__setattr__(self, "extra_matrix", np.zeros((11, 6)))

    @classmethod
    def from_toml(cls, mixer: Mapping, rotor: Mapping, propeller: Mapping,
                  path: str = "mixer") -> "MixerParams":
        """Build from the ``[mixer]``, ``[rotor]`` and ``[propeller]`` tables."""
        xf = get_float(mixer, "longitudinal_crossfeed", path, 0.0, 5.0)
        ycr = get_float(mixer, "yaw_cyclic_ratio", path, 0.0, 5.0)
        gains = {c: get_float(mixer, f"{c}_gain", path, 0.0, 10.0, lo_open=True) for c in COMMANDS}
        cmin = get_float(rotor, "collective_min_deg", "rotor", -10.0, 20.0, unit="deg")
        cmax = get_float(rotor, "collective_max_deg", "rotor", cmin, 30.0, lo_open=True, unit="deg")
        lat = get_float(rotor, "lateral_cyclic_limit_deg", "rotor", 0.0, 30.0, lo_open=True, unit="deg")
        lon = get_float(rotor, "longitudinal_cyclic_limit_deg", "rotor", 0.0, 30.0, lo_open=True, unit="deg")
        pmin = get_float(propeller, "collective_min_deg", "propeller", -30.0, 30.0, unit="deg")
        pmax = get_float(propeller, "collective_max_deg", "propeller", pmin, 60.0, lo_open=True, unit="deg")
        lower = np.tile([cmin, -lat, -lon, pmin], 4) * units.DEG
        upper = np.tile([cmax, lat, lon, pmax], 4) * units.DEG
        active = _active_controls(mixer, path)
        extra = np.zeros((11, 6))
        # the fins with the sign that accelerates as the command does (fin_flap's signs:
        # + elevator nose down, + rudder nose left, + aileron left wing down)
        for row, cmd in ((0, "pitch"), (1, "yaw"), (2, "roll")):
            extra[row, COMMANDS.index(cmd)] = -get_float(mixer, f"fin_{cmd}_gain", path, 0.0, 10.0, default=0.0)
        extra[3:7, COMMANDS.index("heave")] = get_float(
            mixer, "rotor_speed_heave_gain_rpm_per_deg", path, 0.0, 100.0, default=0.0) * (units.RPM / units.DEG)
        return cls(mixing_matrix(gains, xf, ycr) * active[:, None], lower, upper, xf, ycr,
                   tuple(gains[c] for c in COMMANDS), active, extra)

    def with_crossfeed(self, crossfeed: float) -> "MixerParams":
        """A copy with another longitudinal crossfeed ratio (trade studies), in [0, 5]
        as in the vehicle file's ``mixer.longitudinal_crossfeed``."""
        from hla_mj.core.validation import check_range
        crossfeed = check_range(crossfeed, "crossfeed", 0.0, 5.0)
        g = dict(zip(COMMANDS, self.gains))
        return MixerParams(mixing_matrix(g, crossfeed, self.yaw_cyclic_ratio) * self.active[:, None],
                           self.lower, self.upper, float(crossfeed), self.yaw_cyclic_ratio, self.gains,
                           self.active, self.extra_matrix)


def _active_controls(mixer: Mapping, path: str) -> np.ndarray:
    """``[mixer] controls``: the subset of the 16 LPU controls the commands drive (names of
    :data:`CONTROL_NAMES`; default all), as a 0/1 mask."""
    from hla_mj.core.validation import ParameterError
    names = mixer.get("controls", list(CONTROL_NAMES))
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise ParameterError(f"{path}.controls: expected a list of control names, got {names!r}")
    bad = [n for n in names if n not in CONTROL_NAMES]
    if bad:
        raise ParameterError(f"{path}.controls: {bad} are not LPU controls; accepted: {list(CONTROL_NAMES)}")
    return np.array([1.0 if n in names else 0.0 for n in CONTROL_NAMES])


def mixing_matrix(gains: Mapping[str, float], crossfeed: float, yaw_cyclic_ratio: float) -> np.ndarray:
    """The (16, 6) matrix from commands (surge, sway, heave, roll, pitch, yaw) to controls."""
    K = np.zeros((4, 4, 6))  # lpu, control kind, command
    K[:, 3, 0] = gains["surge"]
    K[:, 2, 0] = gains["surge"] * crossfeed
    K[:, 1, 1] = gains["sway"]
    K[:, 0, 2] = gains["heave"]
    K[:, 0, 3] = -gains["roll"] * _RIGHT
    K[:, 0, 4] = gains["pitch"] * _FRONT
    K[:, 3, 5] = -gains["yaw"] * _RIGHT
    K[:, 2, 5] = -gains["yaw"] * yaw_cyclic_ratio * _RIGHT
    return K.reshape(16, 6)


#: The mixer's compiled parameters, by the names of :class:`MixerParams`.
MIXER = params_dtype(MixerParams, {"matrix": (16, 6), "lower": 16, "upper": 16, "active": 16,
                                   "extra_matrix": (11, 6)})


def mixer_record(p: MixerParams):
    """``p`` as a :data:`MIXER` record (built once per parameter object)."""
    return cached_record(p, MIXER)


@jit
def mix_at(x, commands, direct, controls, clipped):
    """Controls ``clip(matrix commands + direct, lower, upper)`` into ``controls`` (16,)
    and ``clipped`` (+1 where the upper limit clipped, -1 the lower, 0 otherwise). ``x``
    a :data:`MIXER` record, ``commands`` (6,), ``direct`` (16,), rad."""
    for i in range(16):
        raw = 0.0
        for j in range(6):
            raw += commands[j] * x.matrix[i, j]
        raw = raw + direct[i]
        lo = x.lower[i]
        hi = x.upper[i]
        controls[i] = min(max(raw, lo), hi)
        clipped[i] = (1.0 if raw > hi else 0.0) - (1.0 if raw < lo else 0.0)


@jit
def mix_extra_at(x, commands, ctrl, first, out):
    """The other 11 control points (fins, rad; rotor and propeller speeds above rated,
    rad/s) into ``out`` (11,): ``ctrl[first + k]`` (the direct inputs) plus
    ``extra_matrix commands``. The fins are clipped to their surfaces' limit by the tail
    model (:func:`hla_mj.forces.tail.flap_incidence_at`)."""
    for i in range(11):
        v = ctrl[first + i]
        for j in range(6):
            v += x.extra_matrix[i, j] * commands[j]
        out[i] = v


@jit_batch
def _mix_batch(x, C, D, out, clipped):
    for j in range(C.shape[0]):
        mix_at(x, C[j], D[j], out[j], clipped[j])


def mix(p: MixerParams, commands: np.ndarray, direct: np.ndarray | None = None,
        out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Controls from commands, clipped to the limits.

    Parameters
    ----------
    p : MixerParams
    commands : array (..., 6)
        Surge, sway, heave, roll, pitch, yaw commands, rad.
    direct : array (..., 16), optional
        Direct control inputs added to the mixer output before clipping, rad.
    out : array (..., 16), optional
        Output buffer.

    Returns
    -------
    controls : array (..., 16)
        Clipped controls, rad.
    clipped : array (..., 16) of int8
        +1 where the upper limit clipped, -1 the lower, 0 otherwise.
    """
    c = np.asarray(commands, dtype=float)
    d = np.zeros(16) if direct is None else np.asarray(direct, dtype=float)
    shape = np.broadcast_shapes(c.shape[:-1], d.shape[:-1])
    n = int(np.prod(shape, dtype=np.int64))
    C = np.ascontiguousarray(np.broadcast_to(c, shape + (6,))).reshape(n, 6)
    D = np.ascontiguousarray(np.broadcast_to(d, shape + (16,))).reshape(n, 16)
    controls = np.empty((n, 16))
    clipped = np.empty((n, 16))
    _mix_batch(mixer_record(p), C, D, controls, clipped)
    controls = controls.reshape(shape + (16,))
    if out is not None:
        out[...] = controls
        controls = out
    return controls, clipped.reshape(shape + (16,)).astype(np.int8)
