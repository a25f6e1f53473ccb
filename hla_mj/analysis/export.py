"""Linear models out of hla_mj (``hla-mj linearize``), and the frequency and step responses
behind ``hla-mj response``.

A linear model record holds, SI throughout (units listed beside the names)::

    x' = A x + B u + G w,    y = C x + D u

``x`` the states (the paper's, :mod:`hla_mj.analysis.linearize`; closed loop: the
plant's states then the six integrators ``i_<channel>``), ``u`` the inputs (open
loop: the six mixer commands and the 16 direct LPU controls, rad; closed loop:
the nine references ``ref_<name>`` and the six feed-forward commands
``pilot_<channel>``), ``w`` the gusts at the hull and the tail (body axes, m/s),
``y`` the outputs (open loop: the states; closed loop: the states, the commands
``cmd_<channel>`` and the sensors ``m_<name>``). The gusts do not feed through
(their ``D`` is zero, checked).

Files: ``.mat`` (MATLAB/Octave: one struct ``model``, ``S = load(f); S.model.A``),
``.npz`` (numpy) and ``.json``, with the same content; :func:`load_linear_model`
reads any of them back.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from hla_mj.analysis.linear_model import STATE_UNITS
from hla_mj.control.controller_file import CHANNELS, MEASUREMENTS, REFERENCES
from hla_mj.core import units
from hla_mj.core.validation import ParameterError
from hla_mj.vehicle.mjcf import CTRL_NAMES

__all__ = ["FORMATS", "linear_model_record", "linear_model_from_record", "save_linear_model", "load_linear_model", "signal_unit",
           "paper_scale", "record_system", "frequency_response", "step_response", "nonlinear_step"]

#: File formats of :func:`save_linear_model`, by suffix.
FORMATS = (".mat", ".npz", ".json")

_MEAS_UNIT = dict(zip(MEASUREMENTS, ("rad",) * 3 + ("rad/s",) * 3 + ("m/s",) * 3 + ("m",) * 3))
_REF_UNIT = dict(zip(REFERENCES, ("m/s",) * 3 + ("rad",) * 3 + ("m",) * 3))
_PAPER = {"m/s": ("ft/s", 1.0 / units.FT), "rad/s": ("deg/s", 1.0 / units.DEG), "rad": ("deg", 1.0 / units.DEG),
          "m": ("ft", 1.0 / units.FT)}


def signal_unit(name: str) -> str:
    """SI unit of a state, input or output name of a linear model record."""
    if name in STATE_UNITS:
        return STATE_UNITS[name]
    if name.startswith("gust_"):
        return "m/s"
    if name in CTRL_NAMES or name.startswith(("cmd_", "pilot_", "i_")):
        return "rad"
    if name.startswith("m_") and name[2:] in _MEAS_UNIT:
        return _MEAS_UNIT[name[2:]]
    if name.startswith("ref_") and name[4:] in _REF_UNIT:
        return _REF_UNIT[name[4:]]
    raise KeyError(name)


def paper_scale(name: str) -> tuple[str, float]:
    """Paper unit of a signal and the factor from its SI value (ft/s, deg, deg/s, ft)."""
    return _PAPER[signal_unit(name)]


def _op_record(op, ship, extra: dict) -> dict:
    c = op.condition
    return {"config": op.config, "speed_ft_s": c.speed / units.FT, "wind_ft_s": c.wind_speed / units.FT,
            "wind_from_deg": float(np.degrees(c.wind_from)), "timestep_s": float(ship.model.opt.timestep),
            "commands_rad": np.asarray(op.commands, dtype=float), "command_names": list(CHANNELS),
            "controls_rad": np.asarray(op.controls, dtype=float),
            "control_names": list(CTRL_NAMES[6:22]),
            "qpos": np.asarray(op.qpos, dtype=float), "qvel": np.asarray(op.qvel, dtype=float),
            "ctrl": np.asarray(op.ctrl, dtype=float), "max_residual_accel": float(op.max_residual),
            **extra}


def linear_model_record(config: str = "unloaded", speed_ft_s: float = 44.0, *, closed_loop: bool = False,
                        wind_ft_s: float = 0.0, wind_from_deg: float = 0.0, vehicle=None, controller=None,
                        check_limits: bool = False) -> dict:
    """Trim and linearize (optionally close the loops); the record :func:`save_linear_model` writes.

    The open-loop states are those of ``hla-mj modes`` (every paper state of the
    configuration), the closed-loop ones those of ``hla-mj modes --closed-loop``,
    so the eigenvalues of ``A`` are the roots those commands print.
    """
    from hla_mj.analysis.trim import trimmed
    kw = {}
    if wind_ft_s:
        kw = {"wind_speed": float(wind_ft_s) * units.FT, "wind_from": float(np.radians(wind_from_deg))}
    with trimmed(config, speed_ft_s, vehicle=vehicle, check_limits=check_limits, **kw) as (ship, op):
        if closed_loop:
            return _closed_record(ship, op, controller)
        from hla_mj.analysis.linearize import linearize
        lin = linearize(op, ship, states="all")
        st = list(lin.all_states)
        inp = list(CTRL_NAMES[:22]) + list(CTRL_NAMES[28:])
        gust = list(CTRL_NAMES[22:28])
        A = lin.A_full.copy()
        B = np.hstack([lin.B_full[:, :22], lin.B_full[:, 28:]])
        G = lin.B_full[:, 22:28].copy()
        C = np.eye(len(st))
        D = np.zeros((len(st), len(inp)))
        rec = _record(A, B, C, D, G, st, inp, st, gust, "open loop: the plant; inputs the mixer commands and "
                      "the 16 LPU controls (both drive the same actuators: use one set), the fin commands "
                      "and the rotor and propeller speeds (issue 27)")
        rec["operating_point"] = _op_record(op, ship, {
            "airspeed_m_s": float(lin.airspeed), "cg_b_m": np.asarray(lin.cg_b, dtype=float),
            "ref_length_m": float(lin.ref_length), "payload_ref_length_m": float(lin.payload_ref_length)})
        return rec


def linear_model_from_record(record: dict):
    """An open-loop record (or its file, reloaded) as a :class:`~hla_mj.analysis.linear_model.LinearModel`,
    for :func:`hla_mj.analysis.modes.modes` and the rest of the Python API."""
    import hla_mj.analysis.linearize  # noqa: F401  (completes STATE_UNITS with the payload's z_p)
    from hla_mj.analysis.linear_model import LinearModel
    names = tuple(record["input_names"]) + tuple(record["gust_names"])
    if sorted(names) != sorted(CTRL_NAMES):
        raise ParameterError("linear model record: not an open-loop record (its inputs are not the ctrl channels)")
    op = record["operating_point"]
    st = tuple(record["state_names"])
    return LinearModel(np.asarray(record["A"], float), np.hstack([record["B"], record["G"]]), st, st,
                       names, str(op["config"]), float(op["airspeed_m_s"]),
                       np.asarray(op["cg_b_m"], float), timestep=float(op["timestep_s"]),
                       ref_length=float(op["ref_length_m"]), payload_ref_length=float(op["payload_ref_length_m"]))


def _closed_record(ship, op, controller) -> dict:
    from hla_mj.analysis.closed_loop import closed_loop_system
    from hla_mj.analysis.loops import schedule_note
    from hla_mj.control.fcs import FlightControlSystem
    fcs = FlightControlSystem(controller, ship=ship)
    cl = closed_loop_system(op, ship, fcs)
    sys = cl.sys
    inl, outl = list(sys.input_labels), list(sys.output_labels)
    gi = [k for k, n in enumerate(inl) if n.startswith("gust_")]
    ui = [k for k, n in enumerate(inl) if not n.startswith("gust_")]
    if np.any(np.asarray(sys.D)[:, gi] != 0.0):
        raise RuntimeError("closed-loop gusts feed through to the outputs (D != 0): not representable")
    st = [n.split("_", 1)[1] for n in sys.state_labels]
    rec = _record(np.asarray(sys.A), np.asarray(sys.B)[:, ui], np.asarray(sys.C), np.asarray(sys.D)[:, ui],
                  np.asarray(sys.B)[:, gi], st, [inl[k] for k in ui], outl, [inl[k] for k in gi],
                  "closed loop: plant and flight control system (linear controller, limits inactive)")
    note = schedule_note(fcs.params, cl.plant.airspeed)
    rec["operating_point"] = _op_record(op, ship, {
        "airspeed_m_s": float(cl.plant.airspeed), "controller_file": str(fcs.params.source.get("file", "")),
        "position_hold": bool(fcs.params.position_hold), "schedule_note": note or ""})
    return rec


def _record(A, B, C, D, G, states, inputs, outputs, gusts, kind) -> dict:
    return {"kind": kind, "A": np.asarray(A, float), "B": np.asarray(B, float), "C": np.asarray(C, float),
            "D": np.asarray(D, float), "G": np.asarray(G, float),
            "state_names": list(states), "state_units": [signal_unit(n) for n in states],
            "input_names": list(inputs), "input_units": [signal_unit(n) for n in inputs],
            "output_names": list(outputs), "output_units": [signal_unit(n) for n in outputs],
            "gust_names": list(gusts), "gust_units": [signal_unit(n) for n in gusts],
            "equations": "x' = A x + B u + G w; y = C x + D u (SI; deviations from the operating point)"}


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return o


def save_linear_model(record: dict, path: str | Path) -> Path:
    """Write a record as ``.mat`` (struct ``model``), ``.npz`` or ``.json`` (by the suffix)."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf not in FORMATS:
        raise ParameterError(f"--out: {path.name!r}: expected a file ending in one of {list(FORMATS)}")
    if suf == ".mat":
        import scipy.io

        def cells(v):
            return np.array(v, dtype=object) if isinstance(v, list) and v and isinstance(v[0], str) else v
        rec = {k: ({kk: cells(vv) for kk, vv in v.items()} if isinstance(v, dict) else cells(v))
               for k, v in record.items()}
        scipy.io.savemat(path, {"model": rec}, long_field_names=True, do_compression=True, oned_as="column")
    elif suf == ".npz":
        flat = {}
        for k, v in record.items():
            if isinstance(v, dict):
                for kk, vv in v.items():
                    flat[f"operating_point.{kk}" if k == "operating_point" else f"{k}.{kk}"] = np.asarray(vv)
            else:
                flat[k] = np.asarray(v)
        np.savez(path, **flat)
    else:
        path.write_text(json.dumps(_jsonable(record), indent=1))
    return path


_MATRICES = ("A", "B", "C", "D", "G")
_LISTS = ("state_names", "state_units", "input_names", "input_units", "output_names", "output_units",
          "gust_names", "gust_units", "command_names", "control_names")


def load_linear_model(path: str | Path) -> dict:
    """Read a file of :func:`save_linear_model` back (matrices as 2-D float arrays, names as lists)."""
    path = Path(path)
    suf = path.suffix.lower()
    out: dict[str, Any] = {}
    if suf == ".mat":
        import scipy.io
        m = scipy.io.loadmat(path, simplify_cells=True)["model"]
        out = dict(m)
    elif suf == ".npz":
        with np.load(path, allow_pickle=False) as z:
            for k in z.files:
                v = z[k]
                v = v.item() if v.ndim == 0 else v
                if "." in k:
                    a, b = k.split(".", 1)
                    out.setdefault(a, {})[b] = v
                else:
                    out[k] = v
    elif suf == ".json":
        out = json.loads(path.read_text())
    else:
        raise ParameterError(f"{path.name!r}: expected a file ending in one of {list(FORMATS)}")
    for k in _MATRICES:
        a = np.asarray(out[k], dtype=float)
        rows = len(out["state_names"]) if k in ("A", "B", "G") else len(out["output_names"])
        out[k] = a.reshape(rows, -1) if a.size else np.zeros((rows, 0))
    for k in _LISTS:
        if k in out:
            out[k] = [str(x) for x in np.atleast_1d(out[k])]
    op = out.get("operating_point", {})
    for k in _LISTS:
        if k in op:
            op[k] = [str(x) for x in np.atleast_1d(op[k])]
    return out


# ----------------------------------------------------------------------------- responses
def record_system(record: dict, input: str, output: str):
    """The SISO ``control.StateSpace`` of one input (or gust) to one output of a record (SI)."""
    import control
    inputs = record["input_names"] + record["gust_names"]
    if input not in inputs:
        raise ParameterError(f"--input: {input!r} is not an input of this model; inputs: {', '.join(inputs)}")
    if output not in record["output_names"]:
        raise ParameterError(f"--output: {output!r} is not an output of this model; outputs: "
                             f"{', '.join(record['output_names'])}")
    Bfull = np.hstack([record["B"], record["G"]])
    Dfull = np.hstack([record["D"], np.zeros((record["D"].shape[0], record["G"].shape[1]))])
    j, i = inputs.index(input), record["output_names"].index(output)
    return control.ss(record["A"], Bfull[:, [j]], record["C"][[i]], Dfull[[i]][:, [j]],
                      inputs=[input], outputs=[output])


def frequency_response(record: dict, input: str, output: str, omega: np.ndarray) -> dict:
    """Magnitude (paper units of output per input, and dB) and phase (deg) against omega (rad/s)."""
    sys = record_system(record, input, output)
    H = np.ravel(sys(1j * np.asarray(omega, dtype=float)))
    uo, so = paper_scale(output)
    ui, si = paper_scale(input)
    H = H * so / si
    mag = np.abs(H)
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(mag)
    return {"omega_rad_s": np.asarray(omega, float), "magnitude": mag, "magnitude_db": db,
            "phase_deg": np.degrees(np.unwrap(np.angle(H))), "magnitude_unit": f"{uo} per {ui}",
            "input": input, "output": output, "input_unit": ui, "output_unit": uo}


def step_response(record: dict, input: str, output: str, t: np.ndarray, amplitude: float) -> np.ndarray:
    """Linear response of one output (its paper unit) to a step of ``amplitude`` (the input's paper unit)."""
    import control
    sys = record_system(record, input, output)
    _, si = paper_scale(input)
    _, so = paper_scale(output)
    r = control.forced_response(sys, T=np.asarray(t, float), U=np.full(len(t), amplitude / si))
    return np.ravel(r.outputs) * so


def nonlinear_step(config: str, speed_ft_s: float, input: str, output: str, t: np.ndarray, amplitude: float, *,
                   closed_loop: bool = False, wind_ft_s: float = 0.0, wind_from_deg: float = 0.0,
                   vehicle=None, controller=None) -> np.ndarray:
    """The nonlinear simulation's response to the same step (change from the trim, paper units).

    From the trim, the input steps at t = 0: a ``ctrl`` channel (open loop, or a
    gust with the loops closed), a reference (``ref_<name>``, relative to the trim)
    or a feed-forward command (``pilot_<channel>``) of the flight control system.
    """
    from hla_mj.analysis.linearize import state_map, state_names
    from hla_mj.analysis.trim import trimmed
    _, si = paper_scale(input)
    _, so = paper_scale(output)
    u = amplitude / si
    kw = {}
    if wind_ft_s:
        kw = {"wind_speed": float(wind_ft_s) * units.FT, "wind_from": float(np.radians(wind_from_deg))}
    t = np.asarray(t, float)
    with trimmed(config, speed_ft_s, vehicle=vehicle, check_limits=False, **kw) as (ship, op):
        op.apply(ship)
        d = ship.data
        dt = float(ship.model.opt.timestep)
        names = state_names(ship)
        fcs = None
        pilot = None
        if closed_loop:
            from hla_mj.control.fcs import FlightControlSystem
            fcs = FlightControlSystem(controller, ship=ship)
            fcs.reset(ship, op)
            m0 = fcs.measure(ship).copy()
            if input.startswith("ref_"):
                fcs.set_reference(relative=True, **{input[4:]: u})
            elif input.startswith("pilot_"):
                pilot = np.zeros(6)
                pilot[CHANNELS.index(input[6:])] = u
        if input in CTRL_NAMES:
            d.ctrl[CTRL_NAMES.index(input)] = op.ctrl[CTRL_NAMES.index(input)] + u
        y0 = state_map(ship, op.qpos, op.qvel)

        def read() -> float:
            if output.startswith("cmd_"):
                j = CHANNELS.index(output[4:])
                return float(d.ctrl[j] - op.ctrl[j])
            if output.startswith("m_"):
                return float(fcs.measure(ship)[MEASUREMENTS.index(output[2:])] - m0[MEASUREMENTS.index(output[2:])])
            k = names.index(output)
            dy = state_map(ship, d.qpos, d.qvel)[k] - y0[k]
            return float((dy + np.pi) % (2 * np.pi) - np.pi) if signal_unit(output) == "rad" else float(dy)

        y = np.zeros(len(t))
        for i, ti in enumerate(t):
            while d.time < ti - 0.5 * dt:
                if fcs is not None:
                    fcs.step(ship, pilot=pilot)
                ship.step()
            y[i] = read()
        return y * so
