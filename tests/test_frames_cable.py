"""Frame conversion and the cable law."""
import numpy as np
import pytest

from hla_mj.forces.cable import cable_tension
from hla_mj.core.frames import R_from_euler, euler_from_R, euler_from_quat_mj, quat_mj_from_euler


def test_euler_round_trip():
    """Closed form: Euler angles survive paper->MuJoCo quaternion->paper."""
    for ang in ([0.1, -0.2, 0.3], [-1.0, 0.5, 2.5], [0, 0, -3.0]):
        assert euler_from_quat_mj(quat_mj_from_euler(*ang)) == pytest.approx(ang, abs=1e-12)
        assert euler_from_R(R_from_euler(*ang)) == pytest.approx(ang, abs=1e-12)


def test_pitch_up_raises_nose_in_mujoco():
    """Convention: positive theta (paper) puts the nose up (+z in MuJoCo's z-up world)."""
    import mujoco
    q = quat_mj_from_euler(0.0, 0.3, 0.0)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    nose = R.reshape(3, 3) @ np.array([1.0, 0, 0])
    assert nose[2] == pytest.approx(np.sin(0.3))
    # Positive psi turns the nose east (MuJoCo -y).
    q = quat_mj_from_euler(0.0, 0.0, 0.3)
    mujoco.mju_quat2Mat(R, q)
    assert (R.reshape(3, 3) @ np.array([1.0, 0, 0]))[1] == pytest.approx(-np.sin(0.3))


def test_cable_never_pushes():
    """The cable law: slack gives zero, taut gives k stretch + c rate, never negative."""
    L0 = np.array([10.0, 10.0, 10.0, 10.0])
    L = np.array([9.0, 10.1, 10.1, 10.1])
    rate = np.array([5.0, 0.0, -100.0, 1.0])
    T = cable_tension(L, rate, L0, 1000.0, 10.0)
    assert T[0] == 0.0                      # slack, even while lengthening
    assert T[1] == pytest.approx(100.0)     # k * stretch
    assert T[2] == 0.0                      # damper cannot make it push
    assert T[3] == pytest.approx(110.0)


def test_cross3_equals_numpy_cross_with_broadcasting():
    """Closed form: hla_mj.core.mathutil.cross3 (the hot path's cross product) equals
    numpy.cross for single vectors, stacks and broadcast shapes."""
    from hla_mj.core.mathutil import cross3
    rng = np.random.default_rng(0)
    for sa, sb in (((3,), (3,)), ((8, 3), (8, 3)), ((3,), (8, 3)), ((5, 1, 3), (4, 3))):
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        assert np.allclose(cross3(a, b), np.cross(a, b), rtol=1e-14, atol=1e-14)
