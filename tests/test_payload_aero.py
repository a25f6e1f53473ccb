"""Container aerodynamics (hla_mj/forces/payload.py): invariants of the pure force
function and the transverse (galloping) force against closed forms."""
import dataclasses
import math

import numpy as np
import pytest

from hla_mj import units
from hla_mj.analysis.modes import analyze
from hla_mj.analysis.sling import hanging_pose, lateral_pendulum
from hla_mj.forces.payload import payload_forces

RHO = 1.225


@pytest.fixture(scope="module")
def params(vehicle):
    return vehicle.components["payload"]


def test_zero_airspeed_and_mirror_symmetry(params):
    """Invariant: no load at zero airspeed and rate; the box is symmetric about its
    x-z plane, so mirroring v, p, r mirrors Y, L, N and keeps X, Z, M."""
    f, m = payload_forces(params, np.zeros(3), np.zeros(3), RHO)
    assert np.all(f == 0.0) and np.all(m == 0.0)
    v = np.array([13.0, 1.7, -0.9])
    w = np.array([0.03, -0.02, 0.05])
    S = np.array([1.0, -1.0, 1.0])
    f1, m1 = payload_forces(params, v, w, RHO)
    f2, m2 = payload_forces(params, v * S, w * -S, RHO)
    assert f2 == pytest.approx(f1 * S, rel=1e-12, abs=1e-12)
    assert m2 == pytest.approx(m1 * -S, rel=1e-12, abs=1e-12)


def test_batched_call_equals_single_calls(params):
    """Vectorization: a (5, 3) batch gives each row's single-call result."""
    rng = np.random.default_rng(3)
    V = rng.normal(0.0, 5.0, (5, 3)) + [13.0, 0.0, 0.0]
    W = rng.normal(0.0, 0.05, (5, 3))
    F, M = payload_forces(params, V, W, RHO)
    for i in range(5):
        f, m = payload_forces(params, V[i], W[i], RHO)
        assert F[i] == pytest.approx(f, rel=1e-12, abs=1e-12)
        assert M[i] == pytest.approx(m, rel=1e-12, abs=1e-12)


def test_transverse_force_slope_and_limit(params):
    """Closed form: the side-force slope at zero incidence is the cross-flow drag's (zero,
    being quadratic) plus the galloping term's 1/2 rho V S_end a1, positive (along the
    motion); at the limit angle s0 the galloping term and its slope vanish (C1), and
    beyond it only the cross-flow drag remains (force against the motion)."""
    U = 13.4
    S_end = params.width * params.height
    dv = 1e-4
    fy = payload_forces(params, np.array([U, dv, 0.0]), np.zeros(3), RHO)[0][1]
    assert params.transverse_slope > 0
    assert fy / dv == pytest.approx(0.5 * RHO * U * S_end * params.transverse_slope, rel=1e-3)
    fz = payload_forces(params, np.array([U, 0.0, dv]), np.zeros(3), RHO)[0][2]
    assert fz == pytest.approx(fy, rel=1e-5)   # the faces' quadratic drag differs at O(dv^2)
    no = dataclasses.replace(params, transverse_slope=0.0)
    s0 = params.transverse_limit
    for s in (s0, s0 + 0.05, 0.9):
        v = U * np.array([math.sqrt(1 - s * s), s, 0.0])
        assert payload_forces(params, v, np.zeros(3), RHO)[0] == pytest.approx(
            payload_forces(no, v, np.zeros(3), RHO)[0], rel=1e-12)
    # slope of the galloping term at s0 is zero: central difference of the difference
    h = 1e-5
    g = [payload_forces(params, U * np.array([1.0, s, 0.0]), np.zeros(3), RHO)[0][1]
         - payload_forces(no, U * np.array([1.0, s, 0.0]), np.zeros(3), RHO)[0][1]
         for s in (math.tan(math.asin(s0)) - h, math.tan(math.asin(s0)) + h)]
    assert abs(g[1] - g[0]) / (2 * h) < 1e-3 * 0.5 * RHO * U * U * S_end * params.transverse_slope


def test_lateral_pendulum_damping_against_compound_pendulum(vehicle):
    """Closed form: the transverse force's lateral derivative Y_v = 1/2 rho U S_end a1
    acting on the compound pendulum about the hull apex line (c.g. a distance d below it)
    gives Delta zeta = -Y_v d^2 / (2 (I_x + m d^2) omega); the payload-only model's
    lateral-pendulum zeta with a1 on, less with a1 off, matches it within 5 %. With the
    vehicle file's a1 the pendulum is unstable, as in the paper's Table 2 line d
    (zeta -0.004); without it, neutral."""
    off = vehicle.with_overrides({"payload.aero": {"transverse_force_slope_per_rad": 0.0}})
    z_on = analyze("payload-only", 44.0, vehicle=vehicle, shares=False).modes["lateral pendulum"]
    z_off = analyze("payload-only", 44.0, vehicle=off, shares=False).modes["lateral pendulum"]
    p = vehicle.components["payload"]
    U = 44.0 * units.FT
    rho = vehicle.rho
    Yv = 0.5 * rho * U * p.width * p.height * p.transverse_slope
    lat = lateral_pendulum(vehicle)
    d = lat["cg_below_axis_m"]
    pose = hanging_pose(vehicle)
    m = pose.mass
    n = np.asarray(lat["axis"])
    Ix = float(n @ pose.inertia @ n)
    dz = -Yv * d * d / (2 * (Ix + m * d * d) * lat["omega_rad_s"])
    assert z_on.zeta - z_off.zeta == pytest.approx(dz, rel=0.05)
    assert z_on.zeta < 0 and abs(z_off.zeta) < 1e-4
