"""Control mixing selection study (issue 27): the command margins of a linear mixer and the
fins' moment authority.

Checks: closed forms of the linear mixer (the first control to saturate along a command is
argmin of limit distance over |gain|), and the fin moment's closed form q S a eta tau delta
times the arm.
"""
import math

import numpy as np
import pytest

from hla_mj.analysis.mixing import command_margins
from hla_mj.forces.fin_flap import fin_mixing_matrix, flap_effectiveness
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES
from hla_mj.vehicle.definition import load_vehicle


def test_command_margins_closed_form():
    """Closed form: two controls driven by one command with gains 1 and -2; the first to
    saturate going up is the one with the smaller room over its gain."""
    K = np.array([[1.0], [-2.0]])
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    m, w = command_margins(K, lo, hi, np.array([0.5, 0.0]))
    assert m[0, 0] == pytest.approx(0.5) and w[0, 0] == 0       # up: control 0 has 0.5 / 1
    assert m[0, 1] == pytest.approx(0.5) and w[0, 1] == 1       # down: control 1 has 1.0 / 2
    m, w = command_margins(np.zeros((2, 1)), lo, hi, np.zeros(2))
    assert np.isinf(m).all() and (w == -1).all()


def test_example_mixer_margins_at_a_hover_collective():
    """The example's 16-control mixer at a uniform 4 deg collective: heave down saturates a
    rotor collective at the -2 deg limit after 6 deg of command, roll and pitch the same."""
    v = load_vehicle()
    m = v.mixer
    u = np.zeros(16)
    u[0::4] = math.radians(4.0)
    mg, w = command_margins(m.matrix, m.lower, m.upper, u)
    h = COMMANDS.index("heave")
    assert math.degrees(mg[h, 1]) == pytest.approx(6.0)
    assert CONTROL_NAMES[w[h, 1]].endswith("rotor_collective")
    assert math.degrees(mg[COMMANDS.index("roll"), 0]) == pytest.approx(6.0)
    assert math.degrees(mg[COMMANDS.index("sway"), 0]) == pytest.approx(12.0)


def test_fin_pitch_moment_closed_form():
    """Closed form: the two ruddervators at elevator delta give the pitch moment
    2 q S a eta tau delta cos(Gamma) |x_ac| (the panel forces along -n, n_z = cos Gamma, plus
    the spanwise arm's part)."""
    from hla_mj.analysis.mixing import FIN_DEFAULTS
    tail = load_vehicle().components["tail"]
    K = fin_mixing_matrix(tail.normal_b, tail.position_b)
    q, d = 1000.0, math.radians(10.0)
    tau = flap_effectiveness(FIN_DEFAULTS["chord_fraction"])
    f = q * tail.panel_area * tail.lift_slope * FIN_DEFAULTS["correction"] * tau * d
    M = sum(np.cross(tail.position_b[i], -tail.normal_b[i]) * f * K[i, 0] for i in range(2))
    g = tail.dihedral
    arm = -tail.position_b[0, 0] * math.cos(g)
    # -x F_z term and z F_x (zero: no x force); the y-z arms cancel between the panels
    assert M[1] == pytest.approx(-2 * f * arm)
    assert M[0] == pytest.approx(0.0, abs=1e-9 * abs(M[1])) and M[2] == pytest.approx(0.0, abs=1e-9 * abs(M[1]))


def test_ganged_fin_gains_closed_form():
    """Closed form: the example's pitch command moves the rotor collectives (range -2 to 20 deg,
    half range 11) by 1 deg per deg, so the elevator that reaches 25 deg with them has the
    gain 25/11; the yaw command moves the propeller collectives (half range 25 deg) by 1 and
    the longitudinal cyclics (12) by 0.5, travel min(25, 24) = 24 deg: rudder gain 25/24."""
    from hla_mj.analysis.mixing import ganged_fin_gains
    v = load_vehicle()
    g = ganged_fin_gains(v.mixer, math.radians(25.0))
    assert g["fin_pitch_gain"] == pytest.approx(25.0 / 11.0)
    assert g["fin_yaw_gain"] == pytest.approx(25.0 / 24.0)


def test_mixing_selection_margins_in_the_step():
    """Independent solution (the step's own mixer): at the unloaded 110 ft/s trims, moving the
    yaw command by its reported margin puts the named control exactly on its limit, and the
    yaw acceleration it gives is the reported margin to 2 % (the mixer is linear, the loads
    nearly so); with the fins added (re-trimmed, elevator free) the trim's elevator is
    deflected and the yaw and pitch margins grow, the rotor controls still saturating first."""
    import mujoco

    from hla_mj.analysis.mixing import mixing_selection, selection_table
    from hla_mj.analysis.trim import trim
    from hla_mj.core import units
    from hla_mj.simulation.airship import Airship
    v = load_vehicle()
    pts = mixing_selection(v, configs=("unloaded",), speeds_ft_s=(110.0,))
    assert [p.mixer for p in pts] == ["16-control", "fins at speed"]
    a, b = pts
    y = COMMANDS.index("yaw")
    ship = Airship(v, "unloaded")
    try:
        op = trim(ship, speed=110.0 * units.FT)
        name = a.which[y][0]
        i = CONTROL_NAMES.index(name)
        op.apply(ship)
        r0 = -ship.data.qacc[ship.hull_dof + 5]
        ship.data.ctrl[y] += a.margin[y, 0]
        mujoco.mj_forward(ship.model, ship.data)
        u = ship.loads.controls[i]
        assert min(abs(u - ship.mixer.upper[i]), abs(u - ship.mixer.lower[i])) < 1e-12
        r1 = -ship.data.qacc[ship.hull_dof + 5]
        assert r1 - r0 == pytest.approx(a.margin[y, 0] * a.accel[y], rel=0.02)
    finally:
        ship.close()
    assert abs(b.fins[0]) > math.radians(0.1) and a.fins[0] == 0.0
    rows = selection_table(pts)
    assert rows[1]["yaw+_deg_s2"] > 1.2 * rows[0]["yaw+_deg_s2"]
    assert rows[1]["pitch+_deg_s2"] > rows[0]["pitch+_deg_s2"]
    assert all(not rows[1][f"{c}{s}_saturates"].endswith("ruddervator")
               for c in ("pitch", "yaw") for s in "+-")
