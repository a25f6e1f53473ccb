"""The mixer box: linking, signs, limits and clipping."""
import numpy as np
import pytest

from hla_mj import units
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES, mix


def _cmd(name, value=1.0):
    c = np.zeros(6)
    c[COMMANDS.index(name)] = value
    return c


def test_linking_as_in_paper(vehicle):
    """The paper's mixing (Sec. II): each command moves only its linked controls."""
    M = vehicle.mixer.matrix
    kinds = np.array([n.split("_", 1)[1] for n in CONTROL_NAMES])
    col = lambda c: M[:, COMMANDS.index(c)]
    nz = lambda v: set(kinds[np.abs(v) > 0])
    assert nz(col("pitch")) == {"rotor_collective"}
    assert nz(col("roll")) == {"rotor_collective"}
    assert nz(col("heave")) == {"rotor_collective"}
    assert nz(col("sway")) == {"rotor_lateral_cyclic"}
    assert nz(col("surge")) == {"propeller_collective", "rotor_longitudinal_cyclic"}
    assert nz(col("yaw")) == {"propeller_collective", "rotor_longitudinal_cyclic"}
    # Differential commands sum to zero over the four LPUs; collective ones do not.
    for c in ("pitch", "roll", "yaw"):
        assert col(c).reshape(4, 4).sum(axis=0) == pytest.approx(np.zeros(4))
    # Crossfeed ratio in the surge channel.
    s = col("surge").reshape(4, 4)
    assert s[:, 2] == pytest.approx(vehicle.mixer.longitudinal_crossfeed * s[:, 3])


def test_clipping_visible(vehicle):
    """Limits: a sway command beyond the 12-deg lateral-cyclic limit is clipped and flagged."""
    p = vehicle.mixer
    controls, clipped = mix(p, _cmd("sway", 20 * units.DEG))
    lat = [CONTROL_NAMES.index(f"lpu{i}_rotor_lateral_cyclic") for i in range(1, 5)]
    assert controls[lat] == pytest.approx(np.full(4, 12 * units.DEG))
    assert np.all(clipped[lat] == 1)
    assert np.count_nonzero(clipped) == 4
    controls, clipped = mix(p, _cmd("sway", -20 * units.DEG))
    assert np.all(clipped[lat] == -1)


def test_direct_controls_and_batch(vehicle):
    """Direct access to the 16 controls adds to the mixer output; batches broadcast."""
    p = vehicle.mixer
    direct = np.zeros(16)
    direct[5] = 0.01
    c1, _ = mix(p, _cmd("heave", 0.1), direct)
    c0, _ = mix(p, _cmd("heave", 0.1))
    assert c1 - c0 == pytest.approx(direct)
    batch = np.stack([_cmd("heave", 0.1), _cmd("pitch", 0.05)])
    cb, _ = mix(p, batch)
    assert cb[1] == pytest.approx(mix(p, batch[1])[0])


def test_crossfeed_copy(vehicle):
    """with_crossfeed changes only the surge channel's cyclic share."""
    p = vehicle.mixer
    q = p.with_crossfeed(0.8)
    diff = q.matrix - p.matrix
    assert np.count_nonzero(diff[:, 1:]) == 0
    assert q.matrix.reshape(4, 4, 6)[:, 2, 0] == pytest.approx(np.full(4, 0.8 * p.gains[0]))
