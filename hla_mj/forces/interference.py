"""Switches of the aerodynamic interference models (the vehicle file's ``[interference]``).

The paper's results use its "basic (noninterference) aerodynamic models"; its ref. 13
describes interference models. Each model here is switchable and all follow one
default, ``enabled``:

=============  ============================================================  ==========
key            model                                                         in the step
=============  ============================================================  ==========
hull_flow      the hull's potential flow (:mod:`hla_mj.forces.hull_flow`) at  yes
               the tail panels' a.c. and the rotor and propeller hubs
=============  ============================================================  ==========

The rotor wakes (:mod:`hla_mj.forces.rotor_wake`) are evaluated at the trims by
:mod:`hla_mj.analysis.interference`; for the example vehicle they reach neither the
hull, the tail, the container nor the other rotors (its rotors sit below the hull's
widest section and outboard of it), so they are not in the step yet.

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
    """
    enabled: bool = False
    hull_flow: bool = False

    @classmethod
    def from_toml(cls, section: Mapping[str, Any] | None, path: str = "interference") -> "InterferenceParams":
        s = section if section is not None else {}
        on = get_bool(s, "enabled", path, default=False)
        return cls(enabled=on, hull_flow=get_bool(s, "hull_flow", path, default=on))
