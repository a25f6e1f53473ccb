"""The component points of the force evaluation, shared by the adapter's paths: the rows
of the point table (hull c.v., two tail panels, four rotor hubs, four propeller hubs, the
rigid payload) and the flip between MuJoCo's body axes (x fwd, y left, z up) and the
paper's (x fwd, y right, z down)."""
from __future__ import annotations

import numpy as np

__all__ = ["P_HULL", "P_TAIL", "P_ROTOR", "P_PROP", "P_PAYLOAD"]

_FLIP = np.array([1.0, -1.0, -1.0])
# Rows of the component-point table.
P_HULL, P_TAIL, P_ROTOR, P_PROP, P_PAYLOAD = 0, slice(1, 3), slice(3, 7), slice(7, 11), 11
