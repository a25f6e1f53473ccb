"""The ground contact's parameters ([ground]) and the pickup's convergence with the step."""
from __future__ import annotations

import copy
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hla_mj.core import units
from hla_mj.core.validation import ParameterError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "experiments"
_CONTACT_GEOMS = ("ground", "container", "envelope", "lpu1_nacelle")


def _solimp(ship) -> dict:
    m = ship.model
    return {n: m.geom_solimp[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)].tolist()
            for n in _CONTACT_GEOMS}


def test_transition_depth_sets_a_smooth_impedance(vehicle):
    """[ground] contact_transition_ft: MuJoCo's impedance rises from zero at first touch
    to 0.95 over that depth on the ground and on every geom that touches it (the pair
    then mixes equal values); without it, MuJoCo's default solimp is kept."""
    from hla_mj import Airship
    from hla_mj.vehicle.ground import ground_params
    depth = vehicle.toml["ground"]["contact_transition_ft"] * units.FT
    assert ground_params(vehicle).transition == pytest.approx(depth)
    ship = Airship(vehicle, "slung", ground_contact=True)
    try:
        for n, s in _solimp(ship).items():
            assert s == pytest.approx([0.0, 0.95, depth, 0.5, 2.0]), n
    finally:
        ship.close()
    toml = copy.deepcopy(vehicle.toml)
    del toml["ground"]["contact_transition_ft"]
    from types import SimpleNamespace
    assert ground_params(SimpleNamespace(toml=toml, timestep=vehicle.timestep)).solimp is None
    with pytest.raises(ParameterError, match=r"contact_transition_ft"):
        Airship(vehicle.with_overrides({"ground": {"contact_transition_ft": 5.0}}), "slung",
                ground_contact=True)


def test_pickup_converges_with_the_step():
    """The pickup through cables taut (11.7 s) and the container rocking on its corners to
    lift-off (14 s), at the 0.01 s ground step and a quarter of it: every recorded channel,
    the ground force included, within 5e-3 of its excursion (scripts/timestep_study.py's
    measure; 1.5 in the ground force with MuJoCo's default solimp)."""
    import sys
    sys.path.insert(0, str(EXAMPLES.parents[1] / "scripts"))
    try:
        import timestep_study as ts
    finally:
        sys.path.pop(0)
    d = copy.deepcopy(dict(ts.cases())["payload_pickup"])
    d["experiment"]["duration_s"] = 15.0
    e, where = ts.error(ts.run(d, 0.01), ts.run(d, 0.0025))
    assert e < 5e-3, (where, e)
    assert np.isfinite(e)
