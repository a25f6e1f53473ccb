"""The control engineer's workflow (issue 28): linear models out, responses, loop margins,
the closed-loop sweep and the schedule over the envelope."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hla_mj.analysis.closed_loop import closed_loop_system
from hla_mj.analysis.export import (linear_model_from_record, linear_model_record, load_linear_model,
                                    save_linear_model)
from hla_mj.analysis.loops import envelope_check, loop_margins, loop_transfer
from hla_mj.analysis.trim import trimmed
from hla_mj.cli import main
from hla_mj.control.controller_file import CHANNELS, load_controller
from hla_mj.control.fcs import FlightControlSystem

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


@pytest.fixture(scope="module")
def slung44():
    with trimmed("slung", 44.0, check_limits=False) as (ship, op):
        fcs = FlightControlSystem(ship=ship)
        cl = closed_loop_system(op, ship, fcs)
        yield ship, op, fcs, cl


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_loop_transfer_closes_to_the_closed_loop(slung44):
    """Independent solution: closing each broken loop L_j in negative feedback gives the
    closed loop's roots (the interconnect's), to rounding."""
    import control
    _, _, fcs, cl = slung44
    for ch in CHANNELS:
        p = control.feedback(loop_transfer(cl, fcs, ch), 1).poles()
        assert len(p) == len(cl.poles)
        assert max(np.min(np.abs(cl.poles - x)) for x in p) < 1e-8, ch


def test_margins_mean_what_they_say(slung44):
    """Closed form: at the gain crossover |L| = 1; scaling the yaw loop by its gain-reduction
    margin puts a closed-loop root on the imaginary axis; adding the delay margin as a pure
    delay gives L(j w) = -1 at the crossover."""
    import control
    _, _, fcs, cl = slung44
    ms = {m.channel: m for m in loop_margins(cl, fcs)}
    assert set(ms) == set(CHANNELS)
    for ch, m in ms.items():
        L = loop_transfer(cl, fcs, ch)
        H = complex(np.ravel(L(1j * m.gain_crossover_rad_s))[0])
        assert abs(abs(H) - 1.0) < 1e-3, ch
    m = ms["yaw"]
    assert np.isfinite(m.gain_reduction_margin_db)
    k = 10 ** (m.gain_reduction_margin_db / 20.0)
    p = control.feedback(k * loop_transfer(cl, fcs, "yaw"), 1).poles()
    assert np.min(np.abs(p.real)) < 1e-3
    # the loop with the smallest delay margin: the delayed return ratio reaches -1
    ch, m = min(ms.items(), key=lambda kv: kv[1].delay_margin_s)
    w, tau = m.gain_crossover_rad_s, m.delay_margin_s
    cands = [w] + [x for x in np.logspace(-3, 1, 2000)]
    L = loop_transfer(cl, fcs, ch)
    vals = [abs(complex(np.ravel(L(1j * x))[0]) * np.exp(-1j * x * tau) + 1.0) for x in cands]
    assert min(vals) < 2e-2


def test_margins_at_44_regression(capsys):
    """Regression snapshot of the design at 44 ft/s, loaded: closed loop stable, every loop
    at least 6 dB and 45 deg, delay margins well above the 20 Hz hold's 25 ms."""
    res = _json(capsys, ["margins", "--config", "loaded", "--speed", "44", "--json"])
    assert res["closed_loop_stable"]
    assert [lp["channel"] for lp in res["loops"]] == list(CHANNELS)
    for lp in res["loops"]:
        assert (lp["gain_margin_db"] is None or lp["gain_margin_db"] >= 6.0)
        assert (lp["gain_reduction_margin_db"] is None or lp["gain_reduction_margin_db"] <= -6.0)
        assert lp["phase_margin_deg"] >= 45.0
        assert lp["delay_margin_s"] > 10 * res["hold_delay_s"]
    yaw = res["loops"][-1]
    # the snapshot as of issue 26's session-8 refit (the tail plates' Munk couple counted
    # once, the drag moved from the LPUs to the hull): -27.47 dB and 87.5 deg before it
    # (the coupled apparent mass), -28.96 dB with its diagonal only, -26.0 before issue 26
    assert yaw["gain_reduction_margin_db"] == pytest.approx(-26.38, abs=0.3)
    assert yaw["phase_margin_deg"] == pytest.approx(87.2, abs=0.5)


@pytest.mark.parametrize("closed", [False, True])
def test_linearize_files_rebuild_the_modes(tmp_path, capsys, closed):
    """Regression against ``hla-mj modes``: the .mat, .npz and .json files reload to the same
    matrices, and their A gives the same roots as `hla-mj modes` (open loop through the same
    mode naming; closed loop through eig) to 1e-12."""
    cl = ["--closed-loop"] if closed else []
    files = [tmp_path / f"m{suf}" for suf in (".mat", ".npz", ".json")]
    for f in files:
        assert main(["linearize", "--config", "slung", "--speed", "44", *cl, "--out", str(f)]) == 0
    capsys.readouterr()
    ref = _json(capsys, ["modes", "--config", "slung", "--speed", "44", *cl, "--json"])
    ev = np.array(sorted((complex(*m["eigenvalue"]) for m in ref["modes"]), key=lambda z: (z.real, z.imag)))
    recs = [load_linear_model(f) for f in files]
    for r in recs[1:]:
        for k in "ABCDG":
            assert np.array_equal(r[k], recs[0][k]), k
        assert r["state_names"] == recs[0]["state_names"] and r["input_names"] == recs[0]["input_names"]
    for r in recs:
        if closed:
            lam = np.linalg.eigvals(r["A"])
            assert max(np.min(np.abs(lam - e)) for e in ev) < 1e-12
            assert r["input_names"][:9] == [f"ref_{n}" for n in ("u", "v", "w", "phi", "theta", "psi",
                                                                  "north", "east", "h")]
        else:
            from hla_mj.analysis.modes import modes
            got = np.array(sorted((m.eigenvalue for m in modes(linear_model_from_record(r))),
                                  key=lambda z: (z.real, z.imag)))
            assert len(got) == len(ev) and np.max(np.abs(got - ev)) < 1e-12
            assert r["gust_names"][0] == "gust_hull_u" and r["G"].shape == (24, 6)
        assert len(r["state_units"]) == len(r["state_names"]) and "rad/s" in r["state_units"]


def test_mat_is_a_struct(tmp_path):
    """The .mat file holds one struct 'model' with the matrices and the names (what MATLAB's
    load gives), read with scipy's plain loadmat."""
    import scipy.io
    rec = linear_model_record("unloaded", 44.0)
    save_linear_model(rec, tmp_path / "u.mat")
    m = scipy.io.loadmat(tmp_path / "u.mat")["model"]
    assert {"A", "B", "C", "D", "G", "state_names", "input_units", "operating_point"} <= set(m.dtype.names)
    A = m["A"][0, 0]
    assert A.shape == rec["A"].shape and np.array_equal(A, rec["A"])
    assert [str(x[0]) for x in m["state_names"][0, 0].ravel()][:3] == ["u", "v", "w"]


def test_linearize_in_wind():
    """Regression: --wind-ft-s trims in the steady wind (hover in an 8 ft/s crosswind): the
    operating point records it, the trim converged, and the side-wind derivative couples v."""
    rec = linear_model_record("unloaded", 0.0, wind_ft_s=8.0, wind_from_deg=90.0)
    op = rec["operating_point"]
    assert op["wind_ft_s"] == pytest.approx(8.0) and op["wind_from_deg"] == pytest.approx(90.0)
    assert op["max_residual_accel"] < 1e-6
    calm = linear_model_record("unloaded", 0.0)
    assert not np.allclose(rec["A"], calm["A"])


def test_response_files_and_nonlinear_overlay(tmp_path, capsys):
    """Independent solution: a small closed-loop pitch-attitude step, linear against the nonlinear
    simulation (the same step, the 20 Hz controller), agree to 3 % of the step; the DC gain of the
    attitude loop is 1 (integral action)."""
    b, s = tmp_path / "b.png", tmp_path / "s.png"
    res = _json(capsys, ["response", "--config", "unloaded", "--speed", "44", "--closed-loop", "--input",
                         "ref_theta", "--output", "theta", "--bode", str(b), "--step", str(s), "--nonlinear",
                         "--duration", "40", "--amplitude", "0.5", "--json"])
    assert b.stat().st_size > 10000 and s.stat().st_size > 10000
    assert res["dc_gain"] == pytest.approx(1.0, abs=1e-3)
    assert res["nonlinear_vs_linear_max_difference"] < 0.03 * 0.5
    assert res["magnitude_unit"] == "deg per deg"
    assert len(res["step_response"]["nonlinear"]) == len(res["step_response"]["t_s"])


def test_response_bad_names_list_the_names(capsys):
    """Bad input: an unknown input or output name is refused with the list of names."""
    assert main(["response", "--input", "cmd_pich", "--output", "theta"]) == 2
    err = capsys.readouterr().err
    assert "'cmd_pich' is not an input" in err and "cmd_pitch" in err and "gust_tail_w" in err
    assert main(["response", "--closed-loop", "--input", "ref_theta", "--output", "thetaa"]) == 2
    err = capsys.readouterr().err
    assert "'thetaa' is not an output" in err and "cmd_yaw" in err and "m_psi" in err


@pytest.mark.parametrize("argv, text", [
    (["modes", "--closed-loop", "--config", "payload-only"], "not supported"),
    (["modes", "--closed-loop", "--config", "moored"], "not supported"),
    (["modes", "--closed-loop", "--compare-paper"], "Table 2 holds open-loop roots"),
    (["modes", "--closed-loop", "--sweep", "0:20:10", "--plot", "x.png"], "--plot"),
    (["modes", "--controller", "x.toml"], "only with --closed-loop"),
    (["linearize", "--closed-loop", "--config", "payload-only", "--out", "x.mat"], "not supported"),
    (["linearize", "--out", "x.txt"], ".mat, .npz or .json"),
    (["margins", "--config", "payload-only"], "not supported"),
])
def test_unsupported_closed_loop_refused(capsys, argv, text):
    """Bad input: a --closed-loop combination that is not supported is refused, not ignored."""
    assert main(argv) == 2
    assert text in capsys.readouterr().err


def test_closed_loop_sweep_returns_closed_loop_roots(capsys):
    """Regression against the single-point closed loop: `modes --closed-loop --sweep` gives the
    closed-loop roots (at 20 ft/s the open loop's sway-yaw divergence, +0.078 1/s, is gone), the
    same as `modes --closed-loop --speed 20`; beyond the schedule the held gains are said."""
    sw = _json(capsys, ["modes", "--closed-loop", "--config", "unloaded", "--sweep", "20:20:1", "--json"])
    pt = sw["points"][0]
    assert sw["closed_loop"] and pt["stable"] and pt["max_real_1_s"] < 0
    one = _json(capsys, ["modes", "--closed-loop", "--config", "unloaded", "--speed", "20", "--json"])
    best = max(m["eigenvalue"][0] for m in one["modes"])
    assert pt["max_real_1_s"] == pytest.approx(best, abs=1e-12)
    ol = _json(capsys, ["modes", "--config", "unloaded", "--speed", "20", "--json"])
    assert max(m["eigenvalue"][0] for m in ol["modes"]) > 0.05
    top = float(load_controller().airspeed[-1] / 0.3048)
    out = _json(capsys, ["modes", "--closed-loop", "--config", "unloaded", "--speed", f"{top + 5:g}", "--json"])
    assert "gains are held" in out["schedule_note"]
    assert main(["modes", "--closed-loop", "--config", "unloaded", "--speed", f"{top + 5:g}"]) == 0
    assert "gains are held" in capsys.readouterr().out


def test_schedule_reaches_140_with_earlier_points_kept():
    """Regression: the schedule ends at 140 ft/s, and its breakpoints up to 100 ft/s hold the
    gains of the original design (the Fig. 8 closed loop at 44 ft/s flies as before)."""
    p = load_controller()
    v = np.round(p.airspeed / 0.3048, 6)
    assert v[-1] == 140.0 and list(v[:5]) == [0, 22, 44, 72, 100]
    assert p.kp[2, 4] == pytest.approx(0.1635703, rel=1e-6)                                # pitch Kp at 44
    assert p.kd[2, 5] == pytest.approx(8.602014, rel=1e-6)                                 # yaw Kd at 44


def test_envelope_end_named_exceptions():
    """Regression of the envelope check at its end (140 ft/s, all three configurations): the
    closed loop is stable, and the only loops under 6 dB / 45 deg are the named exceptions
    (scripts/envelope_check.py runs every 10 ft/s from 0 to 140)."""
    sys.path.insert(0, str(SCRIPTS))
    from envelope_check import KNOWN_EXCEPTIONS
    r = envelope_check(speeds_ft_s=(140.0,), progress=False)
    assert all(pt["stable"] for sw in r["sweeps"].values() for pt in sw["points"])
    found = {(e["config"], e["speed_ft_s"], e["loop"]) for e in r["exceptions"]}
    known = {k for k in KNOWN_EXCEPTIONS if k[1] == 140.0}
    assert found == known


def test_envelope_check_script_help():
    """The envelope check runs as a script (its --help; the full run is minutes)."""
    out = subprocess.run([sys.executable, str(SCRIPTS / "envelope_check.py"), "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "every 10 ft/s" in out.stdout
