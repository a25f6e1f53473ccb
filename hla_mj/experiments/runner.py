"""The experiment runner: builds the ship, trims, applies inputs, gusts and the controller
step by step, records channels, and writes the run folder (``summary.json``, Parquet,
plots, video).
"""
from __future__ import annotations

import copy
import functools
import json
import math
import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.interrupts import signals_deferred as _signals_deferred
from hla_mj.core.interrupts import sigterm_as_interrupt as _sigterm_as_interrupt
from hla_mj.core.outputs import atomic_write_text
from hla_mj.core.validation import ParameterError
from hla_mj.experiments.experiment import (
    Controller,
    Experiment,
    _build_turbulence,
    experiment_from_dict,
    load_experiment,
)
from hla_mj.experiments.signals import InputSchedule
from hla_mj.forces.mixer import CONTROL_NAMES

__all__ = ["Result", "run_experiment", "mujoco_warning_name"]


# ---------------------------------------------------------------------------- running
@dataclass
class Result:
    """What :func:`run_experiment` returns.

    Attributes
    ----------
    recording : hla_mj.experiments.recorder.Recording
    summary : dict
        As written to ``summary.json``.
    point : hla_mj.analysis.trim.OperatingPoint
    completed : bool
        True if the run reached its duration.
    stop_reason : str
    out_dir : Path or None
    files : dict
        Name -> path of what was written.
    """
    recording: Any
    summary: dict
    point: Any
    completed: bool
    stop_reason: str
    out_dir: Path | None = None
    files: dict = field(default_factory=dict)


class _StopCondition(Exception):
    def __init__(self, message: str, step: int = 0):
        super().__init__(message)
        self.step = step


class _Progress:
    """The run's progress bar (tqdm, :func:`hla_mj.core.progress.progress_bar`): simulated
    seconds against the duration, the real-time factor and the ETA; silent off a terminal."""

    _FORMAT = "{desc}: {percentage:5.1f}%|{bar}| t = {n:.1f}/{total:g} s [{elapsed}<{remaining}{postfix}]"

    def __init__(self, total: float, label: str, enabled: bool | None):
        from hla_mj.core.progress import progress_bar
        self.bar = progress_bar(total, label, enabled, unit="s", bar_format=self._FORMAT)
        self.t0, self.last = time.perf_counter(), -1.0

    def update(self, t: float, force: bool = False) -> None:
        if self.bar.disable:
            return
        now = time.perf_counter()
        if not force and now - self.last < 0.25:
            return
        self.last = now
        n = min(max(t, 0.0), self.bar.total)
        self.bar.n = self.bar.total if self.bar.total - n < 1e-6 else n      # the steps' float sum
        el = now - self.t0
        self.bar.set_postfix_str(f"{t / el if el > 0 else 0.0:.2f}x real time", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


@functools.lru_cache(maxsize=1)
def _version_items() -> tuple:
    """The versions of hla_mj, MuJoCo, numpy, Python and pyarrow (looked up once a process)."""
    import platform

    import mujoco

    from hla_mj import __version__
    out = {"hla_mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
           "python": platform.python_version()}
    try:       # the installed version, without importing it (a run that writes no file needs no pyarrow)
        from importlib.metadata import version
        out["pyarrow"] = version("pyarrow")
    except Exception:  # pragma: no cover  (noqa: BLE001: not installed, or no metadata)
        pass
    return tuple(out.items())


def _versions() -> dict:
    """:func:`_version_items` as a new dict (the caller's to keep)."""
    return dict(_version_items())


def _vehicle_of(exp: Experiment):
    from hla_mj.vehicle.definition import Vehicle, load_vehicle
    v = exp.vehicle if isinstance(exp.vehicle, Vehicle) else load_vehicle(exp.vehicle)
    if exp.vehicle_overrides:
        v = v.with_overrides(exp.vehicle_overrides)
    return v


#: Bytes of recorded rows above which a run with an output folder streams them to disk as it
#: records them (:class:`~hla_mj.experiments.recorder.PartWriter`, a page of at most 256 rows
#: held) instead of holding them (``Result.recording`` then holds the rows since the last
#: page; ``data.parquet`` every row).
STREAM_ABOVE = 32 << 20

#: Models kept for reuse by :func:`run_experiment` with ``reuse_model=True`` (a campaign
#: worker): key -> [vehicle, Airship, {trim key: operating point}], the newest last.
_MODELS: dict = {}
_MODELS_MAX = 4


def _model_key(exp: Experiment) -> str | None:
    """The key of an experiment's model: a hash of the vehicle file's resolved content (the
    files it extends merged in), the vehicle folder's files, the overrides, configuration,
    ground contact, mooring overrides and kernel; None for a vehicle given as an object."""
    import hashlib

    from hla_mj.simulation.airship import default_kernel
    from hla_mj.vehicle.definition import default_vehicle_path, models_dir
    from hla_mj.vehicle.derive import resolve_vehicle_file
    if exp.vehicle is not None and not isinstance(exp.vehicle, (str, Path)):
        return None
    p = Path(exp.vehicle) if exp.vehicle is not None else default_vehicle_path()
    folder = [f for f in sorted(p.parent.glob("*")) if f.suffix in (".toml", ".xml", ".stl", ".obj") and f.is_file()]
    memo = _FILE_HASHES.get(str(p))
    if memo is not None and memo[0] == _stamps(memo[1]):
        digest = memo[2]                  # no file it reads changed (size, time stamp)
    else:
        read: list = []
        raw, _ = resolve_vehicle_file(p, models_dir(), files=read)
        h = hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode())
        for f in folder:
            h.update(f.name.encode())
            h.update(f.read_bytes())
        digest = h.hexdigest()
        watched = list(dict.fromkeys([*read, *folder, p.parent]))
        _FILE_HASHES[str(p)] = (_stamps(watched), watched, digest)
    h = hashlib.sha256(digest.encode())
    h.update(json.dumps([exp.vehicle_overrides, exp.config, bool(exp.ground_contact), exp.mooring_overrides,
                         default_kernel()], sort_keys=True, default=str).encode())
    return h.hexdigest()


#: vehicle file -> (stamps, files, digest of their content): :func:`_model_key` reads and
#: hashes a vehicle's files again only when one of them (or its folder) changed.
_FILE_HASHES: dict = {}


def _stamps(files) -> tuple:
    """(size, modification time in ns) of each file (None for one gone)."""
    out = []
    for f in files:
        try:
            st = os.stat(f)
            out.append((st.st_size, st.st_mtime_ns))
        except OSError:
            out.append(None)
    return tuple(out)


def _build(exp: Experiment, reuse: bool):
    """(vehicle, ship, trims cache or None, key): built, or taken from :data:`_MODELS` and reset
    to the state it was built in (time 0, sling attached, mast coupled, calm air, MuJoCo's
    warnings cleared)."""
    from hla_mj.atmosphere.wind import WindField
    from hla_mj.simulation.airship import Airship
    key = _model_key(exp) if reuse else None
    if key is not None and key in _MODELS:
        veh, ship, trims = _MODELS.pop(key)
        _MODELS[key] = [veh, ship, trims]
        mujoco_reset(ship)
        ship.set_wind(WindField())
        ship.reset()
        return veh, ship, trims, key
    veh = _vehicle_of(exp)
    kw = {}
    if exp.mooring_overrides:
        from hla_mj.vehicle.mooring import load_mooring
        kw["mooring"] = load_mooring(veh, overrides=exp.mooring_overrides)
    ship = Airship(veh, exp.config, ground_contact=exp.ground_contact, **kw)
    if key is None:
        return veh, ship, None, None
    while len(_MODELS) >= _MODELS_MAX:
        _MODELS.pop(next(iter(_MODELS)))[1].close()
    trims: dict = {}
    _MODELS[key] = [veh, ship, trims]
    return veh, ship, trims, key


def mujoco_reset(ship) -> None:
    """MuJoCo's ``mj_resetData`` of a ship (the model's defaults: equality constraints on,
    warnings cleared, userdata zero)."""
    import mujoco
    mujoco.mj_resetData(ship.model, ship.data)


def _file_hash(path) -> str | None:
    import hashlib
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def run_experiment(experiment: Experiment | Mapping | str | Path, out: str | Path | None = None, *,
                   video: bool | None = None, progress: bool | None = None,
                   controller: Controller | None = None, overwrite: bool = False,
                   loop: str | None = None, on_event=None, reuse_model: bool = False) -> Result:
    """Run an experiment: trim, simulate with its inputs, record, and write its products.

    Parameters
    ----------
    experiment : Experiment, dict (file form, paper units) or path to a TOML file
    out : path, optional
        Folder for ``data.parquet``, ``summary.json``, ``experiment.json``,
        ``plots/`` and ``video.mp4``; nothing is written without it.
    video : bool, optional
        Force the video on (with the experiment's or default settings) or off.
    progress : bool, optional
        Progress bar on stderr (default: only if stderr is a terminal).
    controller : Controller, optional
        A flight control system (overrides the experiment's).
    overwrite : bool
        Replace an earlier run in ``out`` (its products are removed before this one
        starts); without it a folder holding a run is refused.
    loop : {"compiled", "python"}, optional
        The run loop: the compiled one (:mod:`hla_mj.experiments.run_loop`: the steps
        between the Python calls that need Python run as native code) or the
        step-at-a-time Python loop. Default: the compiled one where the run allows it
        (see :func:`~hla_mj.experiments.run_loop.eligible`; ``summary["run_loop"]`` says
        which ran); "compiled" refuses a run it cannot take. Same channels either way.
    on_event : callable, optional
        Called with each event (lift-off, touchdown, release, ...; the entries of the
        summary's ``events``) as it happens.
    reuse_model : bool
        Keep the vehicle model built for this run and reuse it for the next run of the
        same vehicle file (by its content hash), overrides and configuration, reset to
        its initial state, with its trims (a campaign worker's runs; the results are
        bit-identical to a fresh build).

    Crash safety: ``out`` is checked writable (and free of an earlier run) before the
    trim; the recorded rows go to disk in parts during the run (``data.parts/``,
    joined into ``data.parquet`` at the end); ``summary.json`` is written last, whole
    (temporary file and rename), and names the data's rows and run id; SIGTERM stops
    the run as Ctrl-C does, and a signal while the products are written waits until
    they are (then is raised). A recording larger than :data:`STREAM_ABOVE` (32 MiB) with
    ``out``, or than :func:`~hla_mj.experiments.recorder.memory_budget`, is not kept in
    memory: ``Result.recording`` then holds the last rows (under a page) and the
    summary still covers every sample.

    Returns
    -------
    Result
        Also when the run stopped early (divergence, a stop condition, an
        interrupt): the recording holds what was recorded up to then and
        ``stop_reason`` says why. Trim failure raises :class:`hla_mj.analysis.trim.TrimError`.
    """
    from hla_mj.analysis.trim import trim
    from hla_mj.core.parquet_stream import PAGE_ROWS
    from hla_mj.experiments.recorder import Catalogue, PartWriter, Recorder, RunningStats, memory_budget
    from hla_mj.simulation.airship import SimulationDiverged

    if isinstance(experiment, (str, Path)):
        exp = load_experiment(experiment, controller=controller)
    elif isinstance(experiment, Mapping):
        exp = experiment_from_dict(experiment, controller=controller)
    else:
        exp = experiment
    ctl = controller if controller is not None else exp.controller
    if ctl is not None and not isinstance(ctl, Controller):
        raise ParameterError("controller: expected an hla_mj.experiments.experiment.Controller")
    vspec = exp.video
    if video is True and vspec is None:
        from hla_mj.experiments.render import VideoSpec
        vspec = VideoSpec.from_table(getattr(exp, "_video_table", {}), "video")
    elif video is False:
        vspec = None

    if loop not in (None, "compiled", "python"):
        raise ParameterError(f"loop: {loop!r} is not one of ['compiled', 'python']")
    out = Path(out) if out is not None else None
    if out is not None:
        _prepare_out(out, exp, overwrite)
    wall0 = time.perf_counter()
    veh, ship, trims, model_key = _build(exp, reuse_model)
    t_built = time.perf_counter()
    warnings: list[str] = []
    ok = False
    try:
        # a reused model reuses its trims too, where the state the trim leaves behind does not
        # matter (no contacts, no mast: OperatingPoint.apply sets the whole state)
        tkey = repr((exp.trim, exp.moored_start, exp.trim_free_controls, sorted(exp.trim_held_controls.items()))) \
            if trims is not None and exp.config != "moored" \
            and not ship.ground_contact else None
        if tkey is not None and tkey in trims:
            point = trims[tkey]
        elif exp.config == "moored":      # on the mast: the riding equilibrium in the trim's wind
            from hla_mj.analysis.mooring import moored_operating_point
            point = moored_operating_point(ship, exp.trim, exp.moored_start)
        else:
            point = trim(ship, exp.trim, free_controls=exp.trim_free_controls,
                         held_controls=exp.trim_held_controls)
        if tkey is not None:
            trims[tkey] = point
        point.apply(ship)
        t_trimmed = time.perf_counter()
        for i, dm in enumerate(np.flatnonzero(point.limit_margin < 1.0 * units.DEG)):
            warnings.append(f"trim: {CONTROL_NAMES[dm]} is {point.limit_margin[dm] / units.DEG:.2f} deg "
                            f"from its limit")
        set_experiment_wind(exp, ship, point)

        dt = ship.model.opt.timestep
        n_steps = int(round(exp.duration / dt))
        dec = max(1, int(round(1.0 / (exp.record_rate * dt))))
        if abs(dec * dt * exp.record_rate - 1.0) > 1e-6:
            warnings.append(f"record: rate {exp.record_rate:g} Hz rounded to {1.0 / (dec * dt):g} Hz "
                            f"(a whole number of {dt:g}-s steps)")
        # ctrl is held over each step (MuJoCo); the signals are sampled at mid-step, the
        # hold's second-order approximation (a step at a step boundary still starts there);
        # computed a block of steps at a time, so memory does not grow with the duration
        inputs = InputSchedule(ship.data.ctrl.copy(), exp.inputs, dt, n_steps, point.ctrl)

        if model_key is not None:      # a reused model keeps its catalogue (it depends on the model only)
            if getattr(ship, "_run_catalogue", None) is None:
                ship._run_catalogue = Catalogue(ship)
            cat = ship._run_catalogue.with_controller(ctl) if ctl is not None else ship._run_catalogue
        else:
            cat = Catalogue(ship, ctl)
        rec_names = list(exp.record_channels)
        for c in [c for p in exp.plots for c in p.channels] + list(exp.stop_max_abs) + \
                list(exp.stop_max_abs_delta):
            if c not in rec_names:
                rec_names.append(c)
        n_rows = n_steps // dec + 2
        n_ch = len(cat.select(rec_names))
        need, budget = n_rows * n_ch * 8 + inputs.nbytes, memory_budget()
        # with an output folder, a recording above STREAM_ABOVE streams (a long all-channel run
        # keeps a few MiB in memory); without one, it must fit the memory budget
        keep_all = need <= (min(budget, STREAM_ABOVE) if out is not None else budget)
        if not keep_all and out is None:
            raise ParameterError(f"record: {n_rows} samples of {n_ch} channels need {need / 2**30:.2g} GiB, more "
                                 f"than the {budget / 2**30:.2g} GiB a run may hold in memory; give an "
                                 f"output folder to stream them to disk, or record fewer channels or a lower rate")
        # streamed: the rows go to the file a page at a time (PartWriter), so the run holds one page
        chunk = n_rows if keep_all else max(16, min(PAGE_ROWS, budget // (8 * max(n_ch, 1))))
        recorder = Recorder(cat, rec_names, capacity=chunk)
        recording = recorder.recording
        writer = PartWriter(out, recording.names, recording.units, n_rows) if out is not None else None
        idx = {n: recorder.index(n) for n in recording.names}
        stop_abs = [(idx[c], c, lim) for c, lim in exp.stop_max_abs.items() if c in idx]
        stop_del = [(idx[c], c, lim) for c, lim in exp.stop_max_abs_delta.items() if c in idx]

        if ctl is not None:
            ctl.reset(ship, point)
            n_ctl = max(1, int(round(ctl.sample_time / dt)))
        if exp.heading_offset:
            # moored: the ship at rest turned from the equilibrium, its commands kept; the
            # controller was reset at the equilibrium, so its references stay there
            from hla_mj.analysis.mooring import place_on_mast
            c = point.condition
            place_on_mast(ship, c.psi + exp.heading_offset, c.theta, c.phi)
            ship.forward()
        capture = None
        if vspec is not None:       # (the renderer imported only for a video)
            from hla_mj.experiments.render import FrameCapture
            capture = FrameCapture(ship, vspec, exp.duration, title=exp.name, experiment=exp)
        from hla_mj.experiments.events import EventRunner
        events = EventRunner(ship, exp.events, exp.references, ctl,
                             break_load=veh.payload.sling.break_load if ship.payload_free else None,
                             on_event=on_event)

        meta = {"experiment": exp.describe(), "vehicle": {"name": veh.name, "path": str(veh.path),
                "sha256_16": _file_hash(veh.path), "config": exp.config},
                "versions": _versions(), "seed": exp.seed, "dt_s": dt,
                "record_rate_hz": 1.0 / (dec * dt), "trim": point.summary(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        recording.meta = meta
        if out is not None:
            meta["run_id"] = uuid.uuid4().hex
            atomic_write_text(out / "summary.json", json.dumps(
                {"experiment": exp.name, "run_id": meta["run_id"], "completed": False,
                 "stop_reason": "running (if this stays, the run was killed: data.parts/ holds what "
                                "it recorded)", "data": {"parts": "data.parts"}}, indent=2))
        ship.reset_work()               # the work channels count from the run's start
        row0 = recorder.sample(ship).copy()
        stats = RunningStats(row0, recording.names.index("t_s") if "t_s" in recording.names else 0)
        flushed = [0, time.perf_counter()]

        def flush(final: bool = False) -> None:
            """Rows not yet on disk to the next part (and the running statistics); a
            streamed recording keeps its last part in memory."""
            blk = recording.data[flushed[0]:recording.n]
            stats.update(blk)
            if writer is not None:
                writer.write(blk)
            if keep_all or final:
                flushed[0] = recording.n
            else:
                recording.n = flushed[0] = 0
            flushed[1] = time.perf_counter()

        if capture is not None:
            capture.maybe(ship)
        clip_steps = np.zeros(16)
        clip_first = np.full(16, np.nan)
        bar = _Progress(exp.duration, exp.name, progress)
        stop_reason, completed, divergence = "", False, None
        restore_term = _sigterm_as_interrupt()
        d = ship.data
        k = 0
        t_good = float(d.time)          # time of the last good state
        moor = _MooringWatch(ship)
        if ctl is None:
            n_ctl = 1
        fast = None
        if loop != "python":
            from hla_mj.experiments.run_loop import eligible
            why = eligible(ship, ctl, capture, events)
            if why is None:
                from hla_mj.experiments.run_loop import CompiledLoop
                fast = CompiledLoop(ship, recorder, inputs, None, ctl, n_ctl, dec,
                                    events, [(j, lim, 0) for j, _, lim in stop_abs]
                                    + [(j, lim, 1) for j, _, lim in stop_del])
            elif loop == "compiled":
                raise ParameterError(f"loop: the compiled run loop cannot run this experiment ({why})")
        meta["run_loop"] = "compiled" if fast is not None else "python"
        t_loop0 = time.perf_counter()
        rec0 = recorder.cost_s
        try:
            if fast is not None:
                k, t_good = _run_compiled(fast, n_steps, recording, recorder, chunk, writer, flushed, flush,
                                          events, idx, stop_abs, stop_del, row0, bar, ship)
            else:
                k, t_good = _run_python(ship, n_steps, events, ctl, inputs, n_ctl,
                                        moor, clip_steps, clip_first, dec, recording, recorder, chunk, writer,
                                        flushed, flush, idx, stop_abs, stop_del, row0, capture, bar)
            t_good = float(d.time)
            completed = True
            stop_reason = f"completed: reached t = {d.time:.3f} s"
        except SimulationDiverged as e:
            k, t_good = e.step, e.time_s
            stop_reason = (f"diverged in the step from t = {t_good:.3f} s ({e}; the data end at the last "
                           f"recorded sample inside the range)")
            divergence = {"t_s": t_good, "message": str(e),
                          "out_of_range": {n: {"value": v, "limit": b} for n, (v, b) in e.out_of_range.items()}}
        except _StopCondition as e:
            k = e.step
            t_good = float(d.time)
            stop_reason = str(e)
        except KeyboardInterrupt as e:
            k, t_good = getattr(e, "hla_mj_at", (0, t_good))
            stop_reason = f"interrupted at t = {t_good:.3f} s"
        finally:
            bar.update(t_good, force=True)
            bar.close()
            restore_term()
        t_loop = time.perf_counter() - t_loop0
        flush(final=True)
        if fast is not None:
            clip_steps, clip_first = fast.clip[0], fast.clip[1]
            if moor.on:
                moor.peak, moor.t_peak = fast.mooring_peak()
        for i in np.flatnonzero(clip_steps):
            warnings.append(f"control {CONTROL_NAMES[i]} at its limit for {clip_steps[i] * dt:.2f} s "
                            f"(first at t = {clip_first[i]:.2f} s)")
        for w in range(len(d.warning)):
            if d.warning[w].number:
                warnings.append(f"MuJoCo warning {mujoco_warning_name(w)}: {d.warning[w].number} time(s)")
        if completed or stop_reason.startswith("stop condition"):
            final = ship.flight_state()
        else:   # the state after a divergence is not meaningful: the last recorded sample
            final = {n: float(stats.final[j]) for j, n in enumerate(recording.names)}
            final["source"] = "last recorded sample before the stop"
        wall = time.perf_counter() - wall0
        meta.update({"stop_reason": stop_reason, "completed": completed, "t_end_s": t_good,
                     "wall_time_s": wall, "samples": stats.rows})
        summary = _summary(exp, recording, stats, point, final, warnings, stop_reason, completed,
                           t_good, wall, k + 1 if completed else k, meta)
        summary["events"] = sorted(events.log, key=lambda e: e["t_s"])
        summary["run_loop"] = meta["run_loop"]
        #: where the run's time went, s: model build, trim, the set-up between them and the
        #: loop (wind, schedules, recorder, controller), the loop (stepping, control and
        #: recording), the products (written below, in "write")
        #: the loop's recording (each sample's evaluation, channels, row) and the rest of it
        #: (stepping, control, events, progress, streaming)
        t_rec = recorder.cost_s - rec0 + (fast.recording_s if fast is not None else 0.0)
        summary["cost_s"] = {"build": t_built - wall0, "trim": t_trimmed - t_built,
                             "setup": t_loop0 - t_trimmed, "loop": t_loop,
                             "recording": t_rec, "stepping": t_loop - t_rec}
        if ship.mooring is not None:
            summary["mooring"] = moor.summary()
        if divergence is not None:
            summary["divergence"] = divergence
        if not keep_all:
            summary["warnings"].append(f"record: {stats.rows} samples streamed to disk ({need / 2**30:.2g} GiB "
                                       f"would not fit in memory); Result.recording holds the last rows")
        res = Result(recording, summary, point, completed, stop_reason)
        if out is not None:
            t_w = time.perf_counter()
            with _signals_deferred():
                _write_products(res, exp, out, capture, ship, warnings, progress, writer, keep_all)
            summary["cost_s"]["write"] = time.perf_counter() - t_w
        ok = True
        return res
    except OSError as e:         # a full disk, an output folder gone or made read-only
        from hla_mj.core.outputs import DISK_ERRNOS
        if out is None or e.errno not in DISK_ERRNOS:
            raise
        raise _products_failed(out, e) from None
    finally:
        if model_key is None:
            ship.close()
        elif (not ok or ship.kernel != "native") and model_key in _MODELS:
            _MODELS.pop(model_key)[1].close()      # a run that failed, or left the kernel: not reused


def set_experiment_wind(exp: Experiment, ship, point) -> None:
    """The run's wind: the trim's steady wind plus the experiment's gusts and turbulence,
    anchored now (t = 0), and the forces evaluated with it."""
    from hla_mj.atmosphere.wind import WindField
    dists = [copy.copy(dd) for dd in exp.disturbances]
    turb = [_build_turbulence(s, ship) for s in exp.turbulence_specs]
    steady = point.condition.wind().steady_e if point.wind_e is None else point.wind_e
    wf = WindField(steady, dists + turb)
    ship.set_wind(wf)
    for dd in dists + turb:
        if hasattr(dd, "attach"):
            dd.attach(ship)
    ship.set_wind(wf)
    ship.forward()


def _products_failed(out: Path, err: OSError):
    """After a write failed: remove the partial files, mark the summary (or remove it, if
    even that cannot be written, so that no file says the run is still running), and
    return the one-line error. The flushed parts in ``data.parts/`` stay: they are data."""
    from hla_mj.core.outputs import remove_partial
    from hla_mj.core.validation import ResourceError
    remove_partial(out, "data.parts", "plots")
    what = f"{err.strerror or err}" + (f": {err.filename}" if getattr(err, "filename", None) else "")
    parts = out / "data.parts"
    kept = (f"; {parts} holds the rows flushed before it" if parts.is_dir() and any(parts.glob("part-*"))
            else "")
    try:
        atomic_write_text(out / "summary.json", json.dumps(
            {"completed": False, "stop_reason": f"the run's products could not be written ({what}){kept}",
             "data": {"parts": "data.parts"} if kept else None}, indent=2))
    except OSError:
        try:
            (out / "summary.json").unlink()
        except OSError:
            pass
    return ResourceError(f"out: cannot write the run's products in {out} ({what}){kept}")


def _run_python(ship, n_steps, events, ctl, inputs, n_ctl, moor, clip_steps, clip_first, dec, recording,
                recorder, chunk, writer, flushed, flush, idx, stop_abs, stop_del, row0, capture, bar):
    """The step-at-a-time loop (runs that need Python between the steps: see
    :func:`hla_mj.experiments.run_loop.eligible`). Returns (steps, time of the last good
    state); a stop carries them in the exception (``step``, ``time_s``)."""
    from hla_mj.simulation.airship import SimulationDiverged
    d = ship.data
    k = 0
    t_good = float(d.time)
    n_blk = inputs.block
    try:
        for k in range(n_steps):
            t_good = float(d.time)
            events.before_step(t_good)
            j = k % n_blk
            if j == 0:
                sched, pilot = inputs.rows(k)
            if ctl is not None:
                d.ctrl[6:] = sched[j, 6:]
                if k % n_ctl == 0:
                    ctl.step(ship, float(d.time), pilot[j])
            else:
                d.ctrl[:] = sched[j]
            ship.step(1)
            events.after_step(float(d.time))
            if moor.on:
                moor.update()
            cl = ship.loads.clipped != 0       # of the step's last (4th RK4) evaluation
            if cl.any():
                clip_steps += cl
                new = cl & np.isnan(clip_first)
                clip_first[new] = d.time
            if (k + 1) % dec == 0:
                if recording.n >= chunk or (writer is not None and time.perf_counter() - flushed[1] > 5.0):
                    flush()
                row = recorder.sample(ship)
                events.after_sample(float(d.time), row, idx)
                _check_stops(row, row0, stop_abs, stop_del, float(d.time), k)
            if capture is not None:
                capture.maybe(ship)
            bar.update(d.time)
    except SimulationDiverged as e:
        e.step = k
        raise
    except KeyboardInterrupt as e:
        e.hla_mj_at = (k, t_good)
        raise
    return n_steps - 1, t_good


def _check_stops(row, row0, stop_abs, stop_del, t: float, k: int) -> None:
    for j, c, lim in stop_abs:
        if abs(row[j]) > lim:
            raise _StopCondition(f"stop condition: |{c}| = {abs(row[j]):.4g} > {lim:g} at t = {t:.2f} s", k)
    for j, c, lim in stop_del:
        if abs(row[j] - row0[j]) > lim:
            raise _StopCondition(f"stop condition: |delta {c}| = {abs(row[j] - row0[j]):.4g} > {lim:g} "
                                 f"at t = {t:.2f} s", k)


def _run_compiled(fast, n_steps, recording, recorder, chunk, writer, flushed, flush, events, idx, stop_abs,
                  stop_del, row0, bar, ship):
    """The compiled loop (:mod:`hla_mj.experiments.run_loop`), Python only between its blocks:
    commanded events, Python channels and conditions, stops reported as the Python loop
    reports them, streaming, progress."""
    from hla_mj.experiments import run_loop as rl
    from hla_mj.simulation import limits
    from hla_mj.simulation.airship import SimulationDiverged
    d = ship.data
    nrow = np.zeros(1, dtype=np.int64)
    py_stops = [(j, c, lim, 0) for j, c, lim in stop_abs if fast.py_col[j]] + \
               [(j, c, lim, 1) for j, c, lim in stop_del if fast.py_col[j]]
    try:
        while True:
            if recording.n >= chunk or (writer is not None and time.perf_counter() - flushed[1] > 5.0):
                flush()
            if recording.n >= recording.data.shape[0]:
                recording.data = np.vstack([recording.data, np.full_like(recording.data, np.nan)])
            lim = min(recording.data.shape[0], recording.n + fast.BLOCK_ROWS)
            nrow[0] = recording.n
            pend = [e.at for e in events.pending if e.at is not None]
            code = fast.run(n_steps, recording.data[:lim], nrow, row0, min(pend) if pend else math.inf)
            recording.n = int(nrow[0])
            bar.update(d.time)
            if code == rl.DONE:
                if fast.step < n_steps:         # the end of a block of the input schedule
                    continue
                return n_steps - 1, float(d.time)
            if code == rl.EVENT_TIME:
                events.before_step(float(d.time))
            elif code == rl.CONTROL:            # a Python controller's sample
                fast.ctl.step(ship, float(d.time), fast.pilot_row())
            elif code == rl.SAMPLE:
                row = recording.data[recording.n - 1]
                fast.fill_python(row)
                events.after_sample(float(d.time), row, idx)
                _check_stops(row, row0, [(j, c, lim) for j, c, lim, kd in py_stops if kd == 0],
                             [(j, c, lim) for j, c, lim, kd in py_stops if kd == 1], float(d.time), fast.step - 1)
            elif code == rl.STOPPED:
                if fast.per_sample:         # the sample's Python part, as after any sample
                    row = recording.data[recording.n - 1]
                    fast.fill_python(row)
                    events.after_sample(float(d.time), row, idx)
                i = int(fast.K[7])
                allst = [(j, c, lim) for j, c, lim in stop_abs] + [(j, c, lim) for j, c, lim in stop_del]
                j, c, lim = allst[i]
                row = recording.data[recording.n - 1]
                t = float(d.time)
                if i < len(stop_abs):
                    raise _StopCondition(f"stop condition: |{c}| = {abs(row[j]):.4g} > {lim:g} at t = {t:.2f} s",
                                         fast.step - 1)
                raise _StopCondition(f"stop condition: |delta {c}| = {abs(row[j] - row0[j]):.4g} > {lim:g} "
                                     f"at t = {t:.2f} s", fast.step - 1)
            elif code == rl.DIVERGED:
                t = fast.t_before_failure
                warned = limits.new_mujoco_warnings(d, fast.warn_before) or ["state reset"]
                e = SimulationDiverged(f"simulation diverged in the step from t = {t:.3f} s (MuJoCo warning "
                                       f"{', '.join(warned)}; the state may have been reset)", t,
                                       ship.flight_state(), {w: (1.0, 0.0) for w in warned})
                e.step = fast.step - 1
                raise e
            elif code == rl.OUT_OF_RANGE:
                t = fast.t_before_failure
                off = limits.out_of_range(ship)
                e = SimulationDiverged(f"simulation left its physical range in the step from t = {t:.3f} s: "
                                       f"{limits.describe(off)}", t, ship.flight_state(), off)
                e.step = fast.step - 1
                raise e
    except KeyboardInterrupt as e:
        e.hla_mj_at = (max(fast.step - 1, 0), float(d.time))
        raise


class _MooringWatch:
    """Peak mast load over every physics step and the weak link's release (moored runs)."""

    def __init__(self, ship):
        self.ship = ship
        self.on = ship.mooring is not None and ship.moored
        self.peak = float(np.linalg.norm(ship.mast_force())) if self.on else 0.0
        self.t_peak = float(ship.data.time)

    def update(self) -> None:
        s = self.ship
        if not s.moored:
            self.on = False
            return
        f = float(np.linalg.norm(s.mast_force()))
        if f > self.peak:
            self.peak, self.t_peak = f, float(s.data.time)

    def summary(self) -> dict:
        s = self.ship
        ev = s.break_event
        if ev is not None and ev["load_N"] > self.peak:
            self.peak, self.t_peak = ev["load_N"], ev["time_s"]
        out = {"peak_mast_load_lb": self.peak / units.LBF, "t_peak_s": self.t_peak, "broke": ev is not None,
               "break_load_setting_lb": s.mooring.break_load / units.LBF, "coupled_at_end": bool(s.moored)}
        if ev is not None:
            out.update(break_time_s=ev["time_s"], break_load_lb=ev["load_N"] / units.LBF)
        return out


#: Files and folders of a run in its output folder (an earlier run is any of them).
RUN_PRODUCTS = ("summary.json", "data.parquet", "data.parts", "experiment.json", "plots", "video.mp4")


def _prepare_out(out: Path, exp: Experiment, overwrite: bool) -> None:
    """Before any work: the folder is writable, holds no earlier run (or, with
    ``overwrite``, the earlier run's products are removed whole), and every plot name
    stays inside it."""
    import shutil

    from hla_mj.core.outputs import check_writable_dir, safe_child
    for pl in exp.plots:
        safe_child(out / "plots", pl.name, f"plots name {pl.name!r}", ".png")
    check_writable_dir(out, "out")
    old = [n for n in RUN_PRODUCTS if (out / n).exists()]
    if old and not overwrite:
        raise ParameterError(f"out: folder {out} holds an earlier run ({', '.join(old)}); give --overwrite to "
                             f"replace it, or another folder")
    for n in old:
        q = out / n
        try:
            shutil.rmtree(q) if q.is_dir() and not q.is_symlink() else q.unlink()
        except OSError as e:
            raise ParameterError(f"out: cannot remove the earlier run's {q} ({e.strerror or e})") from None


def mujoco_warning_name(i: int) -> str:
    import mujoco
    try:
        return mujoco.mjtWarning(i).name
    except ValueError:  # pragma: no cover
        return str(i)


def _summary(exp, recording, stats, point, final, warnings, stop_reason, completed, t_end, wall,
             steps, meta) -> dict:
    chans = {n: {"unit": u, **stats.channel(j)} for j, (n, u) in enumerate(zip(recording.names, recording.units))}
    return {
        "experiment": exp.name, "description": exp.description, "completed": completed,
        "stop_reason": stop_reason, "t_end_s": t_end, "duration_s": exp.duration,
        "steps": steps, "samples": stats.rows, "wall_time_s": wall, "run_id": meta.get("run_id"),
        "realtime_factor": t_end / wall if wall > 0 else None,
        "final_state": final, "warnings": list(warnings), "channels": chans,
        "trim": point.summary(), "seed": exp.seed, "versions": meta["versions"],
        "vehicle": meta["vehicle"],
    }


def _write_products(res: Result, exp: Experiment, out: Path, capture, ship, warnings,
                    progress: bool | None = None, writer=None, keep_all: bool = True) -> None:
    """Write the run's products: data first, summary last (atomically), so a summary
    always describes the data beside it."""
    from hla_mj.core.outputs import atomic_write_text, safe_child
    from hla_mj.experiments.recorder import Recording, _json_default
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    if writer is not None:
        files["data"] = str(writer.finish(res.recording.meta, res.recording.descriptions))
    else:
        files["data"] = str(res.recording.save(out / "data.parquet"))
    res.summary["data"] = {"file": "data.parquet", "rows": res.summary["samples"],
                           "columns": len(res.recording.names), "run_id": res.summary.get("run_id")}
    atomic_write_text(out / "experiment.json", json.dumps(exp.describe(), indent=2, default=_json_default))
    files["experiment"] = str(out / "experiment.json")
    if exp.plots and res.summary["samples"] > 1:
        from hla_mj.experiments.response import plot_channels
        rec = res.recording
        if not keep_all:     # the plotted channels only, read back from the file
            import pyarrow.parquet as pq
            cols = [c for c in dict.fromkeys(["t_s"] + [c for p in exp.plots for c in p.channels])
                    if c in rec.names]
            t = pq.read_table(out / "data.parquet", columns=cols)
            data = np.column_stack([t.column(c).to_numpy() for c in cols])
            rec = Recording(cols, [rec.units[rec.names.index(c)] for c in cols], data, data.shape[0], rec.meta,
                            {c: rec.descriptions[c] for c in cols if c in rec.descriptions})
        (out / "plots").mkdir(exist_ok=True)
        for p in exp.plots:
            path = safe_child(out / "plots", p.name, f"plots name {p.name!r}", ".png")
            try:
                plot_channels([(exp.name, rec)], p.channels, path, delta=p.delta,
                              title=p.title or f"{exp.name}: {p.name}")
                files[f"plot_{p.name}"] = str(path)
            except Exception as e:  # a plot must not lose the data
                res.summary["warnings"].append(f"plot {p.name} failed: {e}")
    if capture is not None:
        try:
            t0 = time.perf_counter()
            n = capture.write(out / "video.mp4", progress=progress)
            files["video"] = str(out / "video.mp4")
            res.summary["video"] = {"frames": n, "fps": capture.spec.fps, "width": capture.spec.width,
                                    "height": capture.spec.height, "render_time_s": time.perf_counter() - t0}
        except Exception as e:
            res.summary["warnings"].append(f"video failed: {type(e).__name__}: {e}")
    files["summary"] = str(out / "summary.json")
    res.summary["files"] = files
    atomic_write_text(out / "summary.json", json.dumps(res.summary, indent=2, default=_json_default))
    res.out_dir, res.files = out, files
