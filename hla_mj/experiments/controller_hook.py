"""The controller hook of an experiment: what a flight control system provides to be run
by :func:`hla_mj.experiments.runner.run_experiment`, and the one an experiment file's
``[controller]`` table asks for.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Protocol, runtime_checkable

import numpy as np

from hla_mj.core.validation import ParameterError, check_file_name, did_you_mean, get_bool, get_str
from hla_mj.forces.mixer import COMMANDS

__all__ = ["Controller", "controller_from_table"]


@runtime_checkable
class Controller(Protocol):
    """What a flight control system provides to be run by :func:`run_experiment`.

    Attributes
    ----------
    sample_time : float
        Its update interval, s (a multiple of the physics step is best;
        it is called on the first step at or after each sample instant).

    Methods
    -------
    reset(ship, point)
        Called once at the trim (``point``: the :class:`~hla_mj.analysis.trim.OperatingPoint`);
        initialise integrators from the trim commands.
    step(ship, t, pilot)
        Called at each sample instant ``t`` (s) with ``pilot`` (6,), the
        scheduled command inputs of the experiment (rad, surge sway heave
        roll pitch yaw, deltas from trim: references or feed-forward); must
        write the six commands with ``ship.set_commands``, held until the
        next sample.
    channels() (optional)
        ``{name_with_unit: callable() -> float}``: internals to record.
    """
    sample_time: float

    def reset(self, ship, point) -> None: ...

    def step(self, ship, t: float, pilot: np.ndarray) -> None: ...


def _controller_from_table(table: Mapping, provided=None, path: str = "controller",
                           base_dir: Path | None = None):
    """The controller an experiment file asks for (``None`` when off).

    ``provided`` is a :class:`Controller` given from Python, used when the
    file enables the controller. Otherwise the flight control system of
    issue 7 (:class:`hla_mj.control.fcs.FlightControlSystem`) with the controller
    file ``file`` (relative to ``base_dir``) or, without one, the built-in
    vehicle's; with ``loops`` only those loops closed.
    """
    if not get_bool(table, "enabled", path, default=False):
        return None
    loops = table.get("loops")
    if loops is not None:
        if not isinstance(loops, list) or not loops or not all(isinstance(x, str) for x in loops):
            raise ParameterError(f"{path}.loops: expected a list of loop names (of {list(COMMANDS)})")
        for x in loops:
            if x not in COMMANDS:
                raise ParameterError(f"{path}.loops: {x!r} is not a loop{did_you_mean(x, list(COMMANDS))} "
                                     f"(one of {list(COMMANDS)})")
    if provided is not None:
        return provided                 # a Python controller is used as given (loops too)
    from hla_mj.control.fcs import FlightControlSystem
    hold = get_bool(table, "position_hold", path, default=None) if "position_hold" in table else None
    alt = get_bool(table, "altitude_hold", path, default=None) if "altitude_hold" in table else None
    ff = get_bool(table, "load_feedforward", path, default=False)
    f = check_file_name(get_str(table, "file", path, default=""), f"{path}.file")
    p = None
    if f:
        p = Path(base_dir or ".") / f
        if not p.is_file():
            raise ParameterError(f"{path}.file: controller file {p} not found")
    if loops is None:
        return FlightControlSystem(p, position_hold=hold, load_feedforward=ff, altitude_hold=alt)
    from hla_mj.control.controller_file import load_controller
    params = load_controller(p)
    # the loops named closed (those of them the controller file enables); the others held
    # at their trim command, as the flight control system holds a disabled loop
    enabled = np.asarray(params.enabled, dtype=bool) & np.array([c in loops for c in COMMANDS])
    return FlightControlSystem(params.with_changes(enabled=enabled), position_hold=hold, load_feedforward=ff,
                               altitude_hold=alt)


#: The name the experiment module has used.
controller_from_table = _controller_from_table
