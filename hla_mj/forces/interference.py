"""Switches of the aerodynamic interference models (the vehicle file's ``[interference]``).

The paper's results use its "basic (noninterference) aerodynamic models"; its ref. 13
describes interference models. Each model here is switchable and all follow one
default, ``enabled``:

=============  ============================================================  ==========
key            model                                                         in the step
=============  ============================================================  ==========
hull_flow      the hull's potential flow (:mod:`hla_mj.forces.hull_flow`) at  yes
               the tail panels' a.c. and the rotor and propeller hubs
rotor_wake     each rotor's prescribed momentum wake                          yes
               (:mod:`hla_mj.forces.rotor_wake`): the download on the hull's
               top and on each LPU's nacelle and strut, the wake's velocity
               at the tail panels' a.c. and the propeller hubs
container_wake the rotor wakes' velocity at the payload container (slung or         yes
               rigid), seen by its aerodynamics: the c.g.'s wake velocity in
               its relative velocity, each cross-flow strip's excess over the
               c.g.'s in that strip's cross flow (a download ``q A C_D`` in
               hover under a wake)
=============  ============================================================  ==========

The example's container hangs 77 ft below the hull between the four wakes (0 lb in
:mod:`hla_mj.analysis.interference`'s survey at every speed); ``container_wake`` matters
for a layout whose container lies under a disc. Not in the step: rotor-on-rotor (the
hubs share one height, and a wake only acts below its disc).

Default ``enabled = false``: the calibration (``scripts/calibrate.py``) fitted the
vehicle's free parameters against the paper's results, which the paper computed without
interference; with interference on by default every reproduced table would move by the
interference's own effect and the calibration would be against a different model from
the paper's. A designer studying interference turns it on in the vehicle file (or an
experiment's vehicle override) and compares.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from hla_mj.core.validation import get_bool

__all__ = ["InterferenceParams"]


@dataclass(frozen=True)
class InterferenceParams:
    """Which interference models act (read from ``[interference]``; the table is optional).

    Attributes
    ----------
    enabled : bool
        The default of every model's own switch.
    hull_flow : bool
        The hull's potential flow at the tail panels and the LPU hubs.
    rotor_wake : bool
        The rotor wakes' download (hull top, LPU structure) and their velocity at the
        tail panels and the propeller hubs.
    container_wake : bool
        The rotor wakes' velocity at the payload container, in its aerodynamics.
    """
    enabled: bool = False
    hull_flow: bool = False
    rotor_wake: bool = False
    container_wake: bool = False

    @classmethod
    def from_toml(cls, section: Mapping[str, Any] | None, path: str = "interference") -> "InterferenceParams":
        s = section if section is not None else {}
        on = get_bool(s, "enabled", path, default=False)
        return cls(enabled=on, hull_flow=get_bool(s, "hull_flow", path, default=on),
                   rotor_wake=get_bool(s, "rotor_wake", path, default=on),
                   container_wake=get_bool(s, "container_wake", path, default=on))
