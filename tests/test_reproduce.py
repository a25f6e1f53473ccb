"""``hla-mj reproduce --quick``: the report's structure (regression of the layout, not of
the numbers, which the earlier issues' tests check). One quick run (about 20-40 s on two
cores) serves every test of the module."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

SECTIONS = ("## Summary", "## Table 1", "## Fig. 2", "## Fig. 4", "## Fig. 5", "## Table 2",
            "### Modal ratios", "## Fig. 6", "## Fig. 7", "## Fig. 8", "### Video",
            "## Flight control loop margins at 44 ft/s", "## Beyond the paper: the ship on its mast",
            "### Wind shift on the mast", "### Head to wind with the yaw loop (LPUs holding)",
            "## Beyond the paper: interference and control mixing selection",
            "## Beyond the paper: the turbulence study the paper calls for",
            "## Calibrated parameters",
            "## What the model does not capture", "## Run times")


# One worker runs this file's tests (pytest-xdist --dist loadgroup): its module fixture is
# a whole reproduce run, built once.
pytestmark = pytest.mark.xdist_group("reproduce")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from hla_mj.cli import main
    from hla_mj.core.plotting import FIGURE_CHECK_ENV
    out = tmp_path_factory.mktemp("reproduce")
    with pytest.MonkeyPatch.context() as mp:       # every figure's text checked as it is saved
        mp.setenv(FIGURE_CHECK_ENV, str(out / "figure_check.jsonl"))
        assert main(["reproduce", "--out", str(out), "--quick", "--no-progress"]) == 0

    def no_nan(tok):
        raise AssertionError(f"report.json holds {tok}")
    data = json.loads((out / "report.json").read_text(), parse_constant=no_nan)
    return out, (out / "report.md").read_text(), data


def test_sections_and_referenced_files_exist(report):
    """Every section is present, in order, and every figure, still and video the report
    links to exists beside it (PNG figures in the report's folder)."""
    out, md, data = report
    pos = [md.find(s) for s in SECTIONS]
    assert all(p >= 0 for p in pos), [s for s, p in zip(SECTIONS, pos) if p < 0]
    assert pos == sorted(pos)
    links = re.findall(r"\]\(([^)]+)\)", md)
    for name in ("fig2.png", "fig4.png", "fig5.png", "fig6.png", "fig7_unloaded.png", "fig7_slung.png",
                 "fig8.png", "mooring_load.png", "mooring_modes.png", "mooring_wind_shift.png",
                 "mooring_yaw_hold.png"):
        assert name in links
    assert any(x.endswith(".mp4") for x in links)
    for x in links:
        assert (out / x).is_file() and (out / x).stat().st_size > 0, x
    assert not data["meta"]["errors"]


def test_figures_have_no_raw_mathtext_or_overlapping_labels(report):
    """Every figure the report links (and every other one reproduce saves) was checked
    after its draw (hla_mj.core.plotting.figure_text_problems): no line of any label holds
    unpaired ``$`` (mathtext split over lines, printed raw, as fig8.png's rate-of-climb
    label was) or a formula mathtext cannot parse, no legend entry without points (the
    mooring modes' had two), and no two annotations of one axes overlap (Fig. 4's two
    "V max" labels did, and Fig. 6's speeds near the origin)."""
    out, md, _ = report
    recs = [json.loads(x) for x in (out / "figure_check.jsonl").read_text().splitlines()]
    names = {Path(r["path"]).name for r in recs}
    for name in ("fig2.png", "fig4.png", "fig5.png", "fig6.png", "fig7_unloaded.png", "fig7_slung.png",
                 "fig8.png", "payload_ops.png", "mooring_load.png", "mooring_modes.png", "mooring_yaw_hold.png"):
        assert name in names, name
    bad = {r["path"]: r["problems"] for r in recs if r["problems"]}
    assert not bad, bad


def test_report_text_mended(report):
    """The report's text: the not-modelled table no longer says the mast is missing beside
    its own mooring section; phases print in (-180, 180] (theta leads w was 331 deg); the
    Fig. 7 lateral table is not a table of zeros (the symmetric vehicle's lateral response
    to a surge step is exactly zero: said in words)."""
    _, md, data = report
    assert "No mooring mast" not in md
    for x in data["table2"]["modal_ratios"]:
        if "leads" in x["quantity"]:
            for v in (x["paper"], x["model"]):
                assert v is None or -180.0 < v <= 180.0, x
    sec = md[md.find("## Fig. 7"):md.find("## Fig. 8")]
    assert "| v, ft/s | 0 | 0 |" not in sec
    lat = data["fig7_slung"]["steps"]["10"]["lateral_peak_nonlinear"]
    if max(abs(v) for v in lat.values()) == 0.0:
        assert "mirror-symmetric" in sec


def test_table2_lines_marked_and_numbers_present(report):
    """report.json has Table 2 lines a-e, each cell with the paper's and the model's value and
    a within/outside mark (the same counts as in report.md); the headline targets of Fig. 4
    and 5 are numbers, marked; no NaN anywhere (parse_constant above)."""
    _, md, data = report
    cells = data["table2"]["cells"]
    assert {c["line"] for c in cells} == set("abcde")
    for c in cells:
        assert isinstance(c["paper"], float) and isinstance(c["model"], float), c
        assert isinstance(c["ok"], bool) and isinstance(c["within_tolerance"], bool)
    s = data["table2"]["summary"]
    assert s["cells"] == len(cells) == 46 and s["cells_within"] == sum(c["ok"] for c in cells)
    assert f"**{s['cells_within']}/{s['cells']}** cells" in md
    assert data["table2"]["modal_ratios"]
    for part in ("fig4", "fig5"):
        for row in data[part]["headline"]:
            assert isinstance(row["model"], float) and math.isfinite(row["model"]), row
            assert isinstance(row["within"], bool), row
    assert len(data["table1"]["rows"]) >= 14 and all(isinstance(r["model"], float) for r in data["table1"]["rows"])
    assert all(isinstance(t["holds"], bool) for t in data["fig6"]["trends"])
    assert set(data["fig7_unloaded"]["steps"]) == {"0.16", "2"}
    assert set(data["fig7_slung"]["steps"]) == {"0.2", "10"}
    f8 = data["fig8"]
    assert isinstance(f8["open_loop"]["peak_abs_delta"], float)
    assert isinstance(f8["closed_loop"]["peak_abs_delta"], float)
    assert f8["video"]["run"] == "closed_loop"
    assert data["calibrated_parameters"]["rows"] and data["not_modelled"]


def _script(name: str):
    import importlib.util
    path = Path(__file__).resolve().parent.parent / "scripts" / name
    spec = importlib.util.spec_from_file_location(f"_test_script_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)          # guarded by __main__: defines, does not run
    return mod


def test_calibration_scripts_fit_the_package_list(vehicle):
    """Consistency: scripts/calibrate.py and scripts/calibrate_sling.py fit exactly the
    package's list of calibrated parameters (in its order), read the same values from the
    vehicle file as the report, and every value lies in its stated range."""
    from hla_mj.paper.calibration import CALIBRATED_PARAMETERS, calibrated_parameters
    cal, sling = _script("calibrate.py"), _script("calibrate_sling.py")
    scripts = [(t, k, lo, hi, why) for t, k, lo, hi, why in cal.PARAMETERS] + \
              [("payload.sling", k, lo, hi, why) for k, lo, hi, why in sling.PARAMETERS]
    assert [tuple(p[:5]) for p in CALIBRATED_PARAMETERS] == scripts
    rows, _ = calibrated_parameters(vehicle)
    script_vals = [cal._get(vehicle, t, k) for t, k, *_ in cal.PARAMETERS] + \
        list(sling.current_parameters(vehicle))
    assert [r["value"] for r in rows] == pytest.approx(script_vals, rel=1e-12)
    assert all(r["in_range"] for r in rows), [r["parameter"] for r in rows if not r["in_range"]]


def test_loop_margins_in_the_report(report):
    """The FCS loop margins at 44 ft/s, unloaded and loaded, are in report.json and report.md:
    six loops each, the closed loop stable, phase margins above 45 deg (regression of the design)."""
    _, md, data = report
    g = data["margins"]["configs"]
    assert set(g) == {"unloaded", "loaded"}
    for cfg, d in g.items():
        assert d["closed_loop_stable"] and len(d["loops"]) == 6
        assert all(lp["phase_margin_deg"] > 45.0 for lp in d["loops"]), cfg
        assert f"**{cfg}**, closed loop stable" in md


def test_turbulence_study_runs_and_scales_with_the_intensity(report):
    """The turbulence study (issue 27, beyond the paper): the four campaigns ran every run
    (quick: 2 seeds x 2 severities x 2 interference settings), none failed; and a closed
    form of linear response: light and moderate share their seeds (one realization scaled
    by the Dryden intensities), so at 44 ft/s each RMS attitude response of the moderate
    case over the light one is the intensity ratio of MIL-F-8785C (0.1 W20: 30 kt over
    15 kt, the same at every height up to 1000 ft) within 15 % (the vehicle is near linear
    at these amplitudes)."""
    from hla_mj.atmosphere.turbulence import milspec_scales
    from hla_mj.core import units
    _, md, data = report
    p = data["turbulence_study"]
    assert set(p["campaigns"]) == {"turbulence_study_unloaded_hover", "turbulence_study_unloaded_44",
                                   "turbulence_study_slung_hover", "turbulence_study_slung_44"}
    s_light, _ = milspec_scales(1000.0 * units.FT, "light")
    s_mod, _ = milspec_scales(1000.0 * units.FT, "moderate")
    ratio = float(s_mod[2] / s_light[2])
    for name, c in p["campaigns"].items():
        assert c["runs"] == 4 * p["seeds"] and c["failed"] == 0 and c["diverged"] == 0, name
        if not name.endswith("_44"):
            continue
        by = {(x["severity"], x["metric"]): x for x in c["cases"]}
        for m in ("rms_pitch_deg", "rms_roll_deg", "rms_yaw_deg"):
            r = by[("moderate", m)]["without"]["mean"] / by[("light", m)]["without"]["mean"]
            assert r == pytest.approx(ratio, rel=0.15), (name, m, r)
    assert "paired difference" in md


def test_paired_difference_closed_form():
    """The paired interval of the turbulence study: a constant offset between the settings
    gives that offset with a zero-width interval (closed form), however scattered the
    responses; the relative change is the offset over the mean without; pairs with a
    non-finite member are dropped."""
    import numpy as np

    from hla_mj.paper.turbulence_study import paired_difference
    b = np.array([1.0, 5.0, 2.0, 9.0, np.nan])
    d = paired_difference(b + 0.25, b)
    assert d["n"] == 4
    assert d["mean"] == pytest.approx(0.25) and d["low"] == pytest.approx(0.25)
    assert d["high"] == pytest.approx(0.25)
    assert d["relative"] == pytest.approx(0.25 / 4.25)
