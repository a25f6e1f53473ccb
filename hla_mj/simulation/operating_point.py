"""Applying an operating point to a ship, with the air stream of a held hull (``payload-
only``) restored; shared by linearization and the flight control system.
"""
from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["apply_operating_point"]


def apply_operating_point(operating_point, ship) -> None:
    """``operating_point.apply(ship)``, with the air stream of a held hull restored.

    In the ``payload-only`` configuration the hull is fixed and
    :func:`hla_mj.analysis.trim.trim` makes the flight speed a wind past it;
    ``OperatingPoint.apply`` restores only the condition's own wind, so the
    payload would hang in still air. This puts the trim's air stream back
    (the same expression as the trim's).
    """
    operating_point.apply(ship)
    if not ship.hull_free:
        from hla_mj.atmosphere.wind import WindField
        from hla_mj.core.frames import R_from_euler
        c = operating_point.condition
        R_eb = R_from_euler(c.phi, c.theta, c.psi)
        uv0 = np.array([c.speed, c.speed * np.tan(c.sideslip), 0.0])
        ship.set_wind(WindField(c.wind().steady_e - uv0 @ R_eb.T))
        mujoco.mj_forward(ship.model, ship.data)
