"""Events of an experiment: the sling let go or hooked up, at a time or on a
condition, and the payload's lift-off and touch-down detected and logged.

An experiment file lists its events as ``[[events]]`` tables (paper units)::

    [[events]]
    action = "release"            # release | hookup
    at_s = 20.0                   # at a set time, or
    # when = { channel = "payload_h_ft", below = 0.5 }   # when a channel crosses a level
    # after_s = 5.0               # (with when) not before this time

Every event that happens, commanded or detected, is logged with its time
(``summary.json``: ``events``, a list of ``{"t_s": ..., "event": ...}`` in
time order):

``release``
    the sling lets go: every cable tension is exactly zero from that instant
    (:meth:`hla_mj.simulation.airship.Airship.release_sling`);
``hookup``
    the sling attaches (:meth:`~hla_mj.simulation.airship.Airship.hookup_sling`);
    refused when a cable would start stretched beyond its break load;
``sling_taut`` / ``sling_slack``
    the first cable takes load / the last one goes slack (attached sling);
``liftoff``
    the container leaves the ground: its ground contact force falls to zero
    after it had rested with at least a tenth of its weight, and stays zero
    for a second (logged at the instant it left: a bounce is no lift-off);
``touchdown``
    the container meets the ground again (contact force above 1 % of its weight).

The flight control system carries the load changes with its hook-load
feed-forward (``[controller] load_feedforward = true``,
:meth:`hla_mj.control.fcs.FlightControlSystem._heave_force_derivative`).

Reference schedules of the flight control system (``[[controller.references]]``)
are applied here too, before each physics step::

    [[controller.references]]
    variable = "h"                # u v w (ft/s), phi theta psi (deg), north east h (ft)
    type = "ramp"                 # step | ramp
    start_s = 5.0
    duration_s = 50.0             # ramp only
    change_ft = 100.0             # change_ft_s or change_deg by the variable's unit
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_keys, get_float, get_str

__all__ = ["EventSpec", "ReferenceSchedule", "EventRunner", "ACTIONS", "DETECTED", "parse_events",
           "parse_references"]

#: Commanded events.
ACTIONS = ("release", "hookup")
#: Events the run detects and logs.
DETECTED = ("liftoff", "touchdown", "sling_taut", "sling_slack")

_REF_UNITS = {"u": ("ft_s", units.FT), "v": ("ft_s", units.FT), "w": ("ft_s", units.FT),
              "phi": ("deg", units.DEG), "theta": ("deg", units.DEG), "psi": ("deg", units.DEG),
              "north": ("ft", units.FT), "east": ("ft", units.FT), "h": ("ft", units.FT)}


@dataclass(frozen=True)
class EventSpec:
    """A commanded event (SI).

    Attributes
    ----------
    action : {"release", "hookup"}
    at : float or None
        Time, s.
    channel : str or None
        With a condition: the recorded channel (paper units) it watches.
    above, below : float or None
        The level the channel must cross (one of them).
    after : float
        Not before this time, s.
    """
    action: str
    at: float | None = None
    channel: str | None = None
    above: float | None = None
    below: float | None = None
    after: float = 0.0

    def describe(self) -> dict:
        d = {"action": self.action}
        if self.at is not None:
            d["at_s"] = self.at
        else:
            d["when"] = {"channel": self.channel, **({"above": self.above} if self.above is not None
                                                     else {"below": self.below})}
            d["after_s"] = self.after
        return d


@dataclass(frozen=True)
class ReferenceSchedule:
    """A change of one flight-control reference: a step or a ramp (SI)."""
    variable: str
    type: str
    start: float
    change: float
    duration: float = 0.0

    def value(self, t: float) -> float:
        """The change from the trim reference at time t."""
        s = t - self.start
        if s < 0.0:
            return 0.0
        if self.type == "step" or self.duration <= 0.0:
            return self.change
        return self.change * min(s / self.duration, 1.0)

    def describe(self) -> dict:
        unit, sc = _REF_UNITS[self.variable]
        d = {"variable": self.variable, "type": self.type, "start_s": self.start,
             f"change_{unit}": self.change / sc}
        if self.type == "ramp":
            d["duration_s"] = self.duration
        return d


def parse_events(tables: list, duration: float) -> list[EventSpec]:
    """``[[events]]`` tables into :class:`EventSpec` (checks every field).

    Parameters
    ----------
    tables : list of dict
    duration : float
        The run's length, s: an event after it is refused.
    """
    out = []
    for i, t in enumerate(tables):
        p = f"events[{i}]"
        check_keys(t, ("action", "at_s", "when", "after_s"), p)
        action = get_str(t, "action", p, ACTIONS)
        has_at, has_when = "at_s" in t, "when" in t
        if has_at == has_when:
            raise ParameterError(f"{p}: give either at_s (a time) or when (a condition)")
        if has_at:
            at = get_float(t, "at_s", p, 0.0, 1e5, unit="s")
            if at > duration:
                raise ParameterError(f"{p}.at_s: {at:g} s is after the run ends (experiment.duration_s = "
                                     f"{duration:g} s); accepted 0 to {duration:g} s")
            out.append(EventSpec(action, at=at))
            continue
        w = t["when"]
        if not isinstance(w, Mapping):
            raise ParameterError(f"{p}.when: expected {{channel = ..., above = x}} or {{..., below = x}}")
        check_keys(w, ("channel", "above", "below"), f"{p}.when")
        ch = get_str(w, "channel", f"{p}.when")
        if ("above" in w) == ("below" in w):
            raise ParameterError(f"{p}.when: give one of above or below")
        lvl = get_float(w, "above" if "above" in w else "below", f"{p}.when", -1e12, 1e12)
        after = get_float(t, "after_s", p, 0.0, 1e5, unit="s", default=0.0)
        if after > duration:
            raise ParameterError(f"{p}.after_s: {after:g} s is after the run ends ({duration:g} s)")
        out.append(EventSpec(action, channel=ch, above=lvl if "above" in w else None,
                             below=lvl if "below" in w else None, after=after))
    return out


def parse_references(tables: list) -> list[ReferenceSchedule]:
    """``[[controller.references]]`` tables into :class:`ReferenceSchedule`."""
    out = []
    for i, t in enumerate(tables):
        p = f"controller.references[{i}]"
        if not isinstance(t, Mapping):
            raise ParameterError(f"{p}: expected a table")
        var = get_str(t, "variable", p, tuple(_REF_UNITS))
        unit, sc = _REF_UNITS[var]
        key = f"change_{unit}"
        check_keys(t, ("variable", "type", "start_s", "duration_s", key), p)
        typ = get_str(t, "type", p, ("step", "ramp"), default="step")
        start = get_float(t, "start_s", p, 0.0, 1e5, unit="s", default=0.0)
        dur = get_float(t, "duration_s", p, 0.0, 1e5, lo_open=True, unit="s") if typ == "ramp" else 0.0
        change = get_float(t, key, p, -1e6, 1e6) * sc
        out.append(ReferenceSchedule(var, typ, start, change, dur))
    return out


class EventRunner:
    """Applies an experiment's events and reference schedules during a run, and logs events.

    Parameters
    ----------
    ship : Airship
    events : list of EventSpec
    references : list of ReferenceSchedule
    controller : object or None
        Receives the reference changes (``set_reference``).
    break_load : float, optional
        A cable's break load, N (a hook-up beyond it is refused).
    debounce : float
        s: the container counts as lifted off once it has been off the
        ground this long (its bounces after a drop are not lift-offs); the
        lift-off is logged at the instant it left.
    on_event : callable, optional
        Called with each log entry (``{"t_s", "event", ...}``) as it happens (``hla-mj
        simulate`` prints them).
    """

    def __init__(self, ship, events, references=(), controller=None, break_load: float | None = None,
                 debounce: float = 1.0, on_event=None):
        self.ship = ship
        self.on_event = on_event
        self.pending = list(events)
        self.references = list(references)
        self.controller = controller
        self.break_load = break_load
        self.debounce = float(debounce)
        self.log: list[dict] = []
        if (self.pending or self.references) and not ship.payload_free and \
                any(e.action in ACTIONS for e in self.pending):
            raise ParameterError(f"events: {self.pending[0].action} needs a slung payload "
                                 f"(vehicle.config = 'slung'), not {ship.config!r}")
        if self.references and (controller is None or not hasattr(controller, "set_reference")):
            raise ParameterError("controller.references: needs the flight control system on "
                                 "(controller.enabled = true)")
        v = ship.vehicle
        self._weight = v.payload.mass * v.g if ship.has_payload_body else 0.0
        self._watch_ground = ship.ground_contact and ship.payload_free
        self._on_ground = self._watch_ground and ship.payload_ground_force() > 0.1 * self._weight
        self._rested = self._on_ground
        self._t_off = None
        self._taut = self._sling_loaded()

    def _sling_loaded(self) -> bool:
        T = self.ship.loads.cable_tension
        return bool(T is not None and self.ship.sling_attached and np.any(np.asarray(T) > 0.0))

    def _record(self, t: float, event: str, **extra) -> None:
        entry = {"t_s": round(float(t), 6), "event": event, **extra}
        self.log.append(entry)
        if self.on_event is not None:
            self.on_event(entry)

    def before_step(self, t: float) -> None:
        """Reference schedules at time t (before the controller's update)."""
        if self.references:
            changes: dict[str, float] = {}
            for r in self.references:
                changes[r.variable] = changes.get(r.variable, 0.0) + r.value(t)
            self.controller.set_reference(relative=True, **changes)
        for e in [e for e in self.pending if e.at is not None and e.at <= t + 1e-9]:
            self._fire(e, t)

    def after_sample(self, t: float, row: np.ndarray, index: Mapping[str, int]) -> None:
        """Conditions on the recorded row at time t (paper units)."""
        for e in [e for e in self.pending if e.at is None and t + 1e-9 >= e.after]:
            j = index.get(e.channel)
            if j is None:
                continue
            x = row[j]
            if (e.above is not None and x > e.above) or (e.below is not None and x < e.below):
                self._fire(e, t)

    def after_step(self, t: float) -> None:
        """Detect lift-off, touch-down and the sling's first load after a step ending at t."""
        s = self.ship
        if self._watch_ground:
            f = s.payload_ground_force()
            if self._on_ground:
                if f > 0.1 * self._weight:
                    self._rested = True
                if f > 0.0:
                    self._t_off = None
                elif self._rested:
                    if self._t_off is None:
                        self._t_off = t
                    if t - self._t_off >= self.debounce - 1e-9:   # off the ground for good
                        self._on_ground = False
                        self._record(self._t_off, "liftoff")
            elif f > 0.01 * self._weight:
                self._on_ground = True
                self._t_off = None
                self._record(t, "touchdown")
        if s.payload_free:
            taut = self._sling_loaded()
            if taut != self._taut:
                self._taut = taut
                self._record(t, "sling_taut" if taut else "sling_slack")

    def _fire(self, e: EventSpec, t: float) -> None:
        self.pending.remove(e)
        s = self.ship
        if e.action == "release":
            if not s.sling_attached:
                raise ParameterError(f"events: release at t = {t:.2f} s, but the sling is not attached")
            fz = s.hook_load()
            s.release_sling()
            self._record(t, "release", load_lb=round(fz / units.LBF, 3))
        else:
            if s.sling_attached:
                raise ParameterError(f"events: hookup at t = {t:.2f} s, but the sling is already attached")
            try:
                s.hookup_sling(self.break_load)
            except ValueError as err:
                raise ParameterError(f"events: {err}") from None
            self._record(t, "hookup")
        self._taut = self._sling_loaded()
