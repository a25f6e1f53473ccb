"""Campaigns (hla_mj.campaign): rows written, resume, failed rows, statistics, seeded draws, bad input.

The campaigns are tiny (2-s Fig. 8 runs at 10 Hz) on an in-process Dask
cluster; one test uses a process-based 2-worker LocalCluster.
"""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hla_mj.experiments.campaign import (campaign_from_dict, describe, exceedance, load_campaign, run_campaign,
                             wilson_interval)
from hla_mj.core.validation import ParameterError

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "examples" / "experiments"


def _table(runs=3, speeds=(44.0,), seed=4, extra_outputs=None):
    t = {
        "campaign": {"name": "t", "experiment": "fig8_open_loop.toml"},
        "set": {"experiment.duration_s": 2.0, "record.rate_hz": 10.0, "gusts.0.start_s": 0.2,
                "gusts.0.duration_s": 1.5},
        "sweep": {"trim.speed_ft_s": list(speeds)},
        "monte_carlo": {"runs": runs, "seed": seed, "draw": {
            "gusts.0.peak_ft_s": {"dist": "uniform", "low_ft_s": 2.0, "high_ft_s": 8.0},
            "gusts.0.direction": {"dist": "choice", "values": ["down", "up"]}}},
        "outputs": {"peak_pitch_deg": {"kind": "peak", "channel": "theta_deg", "limit": 0.05},
                    "peak_q_deg_s": {"kind": "peak", "channel": "q_deg_s"},
                    "theta_at_1_deg": {"kind": "value_at", "channel": "theta_deg", "time_s": 1.0,
                                       "delta": True}},
    }
    t["outputs"].update(extra_outputs or {})
    return t


def _camp(**kw):
    return campaign_from_dict(_table(**kw), base_dir=EXPERIMENTS)


@pytest.fixture(scope="module")
def client():
    """An in-process Dask cluster (threads; the campaign's lock runs one simulation at a time)."""
    from distributed import Client
    c = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0")
    yield c
    c.close()


def _rows(out):
    return pd.read_parquet(Path(out) / "runs.parquet").sort_values("run_id").reset_index(drop=True)


def test_small_campaign_writes_one_row_per_run(client, tmp_path):
    """Every planned run is a row with its inputs (as planned), status ok, finite metrics
    that agree with the run's own summary, and a wall time; summary.md and the --json keys."""
    camp = _camp(runs=3, speeds=(30.0, 44.0))
    rep = run_campaign(camp, tmp_path, client=client, histories=True)
    assert {k: rep[k] for k in ("runs", "ran", "skipped", "failed")} == \
        {"runs": 6, "ran": 6, "skipped": 0, "failed": 0}
    df = _rows(tmp_path)
    assert list(df["run_id"]) == list(range(6))
    plan = camp.plan()
    for r, spec in zip(df.itertuples(index=False), plan):
        for p, v in spec.inputs.items():
            assert df.loc[r.run_id, p] == v
    assert set(df["status"]) == {"ok"}
    assert np.isfinite(df[["peak_pitch_deg", "peak_q_deg_s", "theta_at_1_deg", "wall_s"]].to_numpy()).all()
    assert (df["peak_pitch_deg"] >= df["theta_at_1_deg"].abs()).all()
    # the peak is the run's own summary field: check one run's history against it
    from hla_mj.experiments.recorder import Recording
    rec = Recording.load(tmp_path / "runs" / "run-000004.parquet")
    th = rec["theta_deg"]
    assert df.loc[4, "peak_pitch_deg"] == pytest.approx(np.max(np.abs(th - th[0])), rel=1e-12)
    assert (tmp_path / "summary.md").read_text().count("| peak_pitch_deg |") == 2
    assert json.loads((tmp_path / "campaign.json").read_text())["hash"] == camp.hash()


def test_resume_skips_exactly_the_finished_runs(client, tmp_path):
    """--max-runs 2 runs runs 0 and 1; the second call runs only 2..4 and leaves 0 and 1 as
    they were; a third call runs nothing; a changed campaign is refused unless restart."""
    camp = _camp(runs=5)
    r1 = run_campaign(camp, tmp_path, client=client, max_runs=2, summary=False)
    assert (r1["ran"], r1["skipped"], r1["remaining"]) == (2, 0, 3)
    first = _rows(tmp_path)
    assert list(first["run_id"]) == [0, 1]
    r2 = run_campaign(camp, tmp_path, client=client, summary=False)
    assert (r2["ran"], r2["skipped"], r2["remaining"]) == (3, 2, 0)
    second = _rows(tmp_path)
    assert list(second["run_id"]) == [0, 1, 2, 3, 4]
    pd.testing.assert_frame_equal(second.iloc[:2], first)        # untouched, wall times included
    r3 = run_campaign(camp, tmp_path, client=client, summary=False)
    assert (r3["ran"], r3["skipped"]) == (0, 5)
    changed = _camp(runs=5, seed=5)
    with pytest.raises(ParameterError, match="--restart"):
        run_campaign(changed, tmp_path, client=client)
    r4 = run_campaign(changed, tmp_path, client=client, restart=True, max_runs=1, summary=False)
    assert (r4["ran"], r4["skipped"]) == (1, 0)
    assert list(_rows(tmp_path)["run_id"]) == [0]


def test_failing_run_becomes_a_failed_row(client, tmp_path):
    """A sweep point beyond the vehicle's maximum speed (250 ft/s: no trim within the control
    limits) gives failed rows naming the TrimError; the other point's runs go on."""
    rep = run_campaign(_camp(runs=2, speeds=(44.0, 250.0)), tmp_path, client=client)
    assert rep["failed"] == 2 and rep["ran"] == 4
    df = _rows(tmp_path)
    bad = df[df["trim.speed_ft_s"] == 250.0]
    assert set(bad["status"]) == {"failed"}
    assert bad["reason"].str.startswith("TrimError: no trim within the control limits").all()
    assert bad["peak_pitch_deg"].isna().all()
    assert set(df.loc[df["trim.speed_ft_s"] == 44.0, "status"]) == {"ok"}
    assert "TrimError" in (tmp_path / "summary.md").read_text()


def test_statistics_against_numpy(client, tmp_path):
    """describe() and the summary.md table equal numpy's mean, std (n - 1) and percentiles of
    the same rows; the Wilson interval matches its closed form and known values."""
    camp = _camp(runs=6)
    run_campaign(camp, tmp_path, client=client)
    df = _rows(tmp_path)
    x = df["peak_pitch_deg"].to_numpy()
    s = describe(x)
    assert s["n"] == 6
    assert s["mean"] == pytest.approx(np.mean(x), rel=1e-14)
    assert s["std"] == pytest.approx(np.std(x, ddof=1), rel=1e-14)
    for q in (5, 50, 95):
        assert s[f"p{q}"] == pytest.approx(np.percentile(x, q), rel=1e-14)
    line = next(ln for ln in (tmp_path / "summary.md").read_text().splitlines()
                if ln.startswith("| speed_ft_s=44 | peak_pitch_deg |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert float(cells[3]) == pytest.approx(np.mean(x), rel=1e-3)
    assert float(cells[4]) == pytest.approx(np.std(x, ddof=1), rel=1e-3)
    # exceedance of the 0.05-deg limit, counted by hand
    m = camp.metrics[0]
    e = exceedance(m, x)
    k = int((x > 0.05).sum())
    assert (e["k"], e["n"]) == (k, 6)
    lo, hi = wilson_interval(k, 6)
    p, z = k / 6, 1.959963984540054
    c = (p + z * z / 12) / (1 + z * z / 6)
    h = z * math.sqrt(p * (1 - p) / 6 + z * z / 144) / (1 + z * z / 6)
    assert (lo, hi) == pytest.approx((max(0, c - h), min(1, c + h)), abs=1e-12)
    assert wilson_interval(0, 10)[1] == pytest.approx(0.27753, abs=1e-5)   # published value
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert exceedance(m, np.array([0.0, 0.1]), diverged=1)["k"] == 2       # diverged counts as exceeding


def test_seeded_draws_do_not_depend_on_order():
    """The same seed gives the same inputs whichever order the samples are drawn in; another
    seed other inputs; adding a draw leaves the others' values unchanged; runs start sample by
    sample across the sweep points."""
    camp = _camp(runs=8, speeds=(30.0, 44.0))
    fwd = [camp.sample_inputs(k) for k in range(8)]
    rev = [camp.sample_inputs(k) for k in reversed(range(8))][::-1]
    assert fwd == rev
    assert [r.inputs for r in camp.plan()] == [r.inputs for r in _camp(runs=8, speeds=(30.0, 44.0)).plan()]
    # common random numbers: sample k is the same at both sweep points
    plan = camp.plan()
    assert all(plan[k].inputs["gusts.0.peak_ft_s"] == plan[8 + k].inputs["gusts.0.peak_ft_s"] for k in range(8))
    assert fwd != [_camp(runs=8, seed=5).sample_inputs(k) for k in range(8)]
    t = _table(runs=8)
    t["monte_carlo"]["draw"]["turbulence.seed"] = {"dist": "seed"}
    more = campaign_from_dict(t, base_dir=EXPERIMENTS)
    assert [{k: v for k, v in more.sample_inputs(i).items() if k != "turbulence.seed"}
            for i in range(8)] == [_camp(runs=8).sample_inputs(i) for i in range(8)]
    # runs start sample by sample across the sweep points: a part of a campaign is balanced
    from hla_mj.experiments.campaign.engine import interleaved
    assert [(r.sample, r.point) for r in interleaved(plan)[:4]] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    vals = np.array([d["gusts.0.peak_ft_s"] for d in fwd])
    assert ((vals >= 2.0) & (vals <= 8.0)).all()


def test_same_rows_with_two_worker_processes(client, tmp_path):
    """One in-process worker and two worker processes (LocalCluster) give the same inputs and
    the same metrics, run for run (seeded draws, deterministic simulation)."""
    from distributed import Client, LocalCluster
    camp = _camp(runs=4)
    run_campaign(camp, tmp_path / "one", client=client, summary=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc, \
            Client(lc) as c2:
        c2.wait_for_workers(2)             # both processes up before the runs go out (a loaded machine)
        rep = run_campaign(camp, tmp_path / "two", client=c2, summary=False)
    a, b = _rows(tmp_path / "one"), _rows(tmp_path / "two")
    _check_costs(b, rep["wall_s"])
    cols = ["run_id", "gusts.0.peak_ft_s", "gusts.0.direction", "status", "peak_pitch_deg",
            "peak_q_deg_s", "theta_at_1_deg"]
    pd.testing.assert_frame_equal(a[cols], b[cols])     # the cost_*_s columns are timings: not compared
    assert b["worker"].nunique() == 2


def _check_costs(df, wall_s):
    """Every run's costs finite and >= 0, its own within its wall time; a worker's runs with
    their scheduling within the campaign's wall time (a worker runs one batch at a time) and
    one run's loop (its first batch's completion notice may wait for the compiled loop of
    its next, which holds the GIL: the documented bias of the first batch's round trip),
    and the client's writing within the wall time."""
    from hla_mj.experiments.campaign.worker import COSTS
    costs = df[[f"cost_{k}_s" for k in COSTS]].to_numpy(dtype=float)
    assert np.isfinite(costs).all() and (costs >= 0).all()
    own = df[[f"cost_{k}_s" for k in ("build", "trim", "setup", "loop")]].sum(axis=1)
    assert (own <= df["wall_s"]).all()
    per_worker = (df["wall_s"] + df["cost_scheduling_s"]).groupby(df["worker"]).sum()
    assert (per_worker <= wall_s + df["cost_loop_s"].max()).all(), (per_worker, wall_s)
    assert df["cost_writing_s"].sum() <= wall_s


def test_scheduling_and_writing_costs_fit_in_the_wall_time(client, tmp_path):
    """Invariant: every run has a finite cost_scheduling_s and cost_writing_s >= 0 (a batch's
    in equal shares: equal within a batch), and a worker's runs (wall_s) with their
    scheduling sum to no more than the campaign's wall time (and one run's loop: see
    _check_costs), the writing likewise (the runs, 60 s of flight, are most of it: a
    scheduling measured from the submission, the wait behind the other batches in it,
    sums to about three times the wall time and fails); summary.md lists them."""
    from hla_mj.experiments.campaign import write_summary
    from hla_mj.experiments.campaign.engine import batches
    t = _table(runs=8)
    t["set"]["experiment.duration_s"] = 60.0
    camp = campaign_from_dict(t, base_dir=EXPERIMENTS)
    rep = run_campaign(camp, tmp_path, client=client, summary=False)
    df = _rows(tmp_path)
    assert len(df) == 8 and (df["status"] == "ok").all()
    _check_costs(df, rep["wall_s"])
    # the report's per-run means are the rows' (the CLI's --json prints them)
    means = rep["cost_per_run_s"]
    assert {"wall_s", "cost_build_s", "cost_scheduling_s", "cost_writing_s"} <= set(means)
    for c, v in means.items():
        assert v == pytest.approx(float(df[c].mean()), rel=1e-5, abs=1e-6)
    write_summary(tmp_path, camp)
    groups = batches([{"case": camp.case(r)} for r in camp.plan()], 1)
    assert len(groups) > 2
    for g in groups:
        assert df.loc[g, "cost_scheduling_s"].nunique() == 1 and df.loc[g, "cost_writing_s"].nunique() == 1
    text = (tmp_path / "summary.md").read_text()
    assert "| `cost_scheduling_s` | 8 |" in text and "| `cost_writing_s` | 8 |" in text


def _die_once(marker):
    """Kill this worker process the first time (a crash mid-run), return its pid after."""
    import os
    p = Path(marker)
    if not p.exists():
        p.write_text("died")
        os._exit(1)
    return os.getpid()


def test_a_dead_workers_run_is_rescheduled(tmp_path):
    """A worker process that dies mid-task has the task run again on a live worker: the
    engine's as_finished still yields its result (Dask's rescheduling, through our loop)."""
    from distributed import Client, LocalCluster
    from hla_mj.experiments.campaign import as_finished
    marker = tmp_path / "marker"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as lc, \
            Client(lc) as c:
        got = list(as_finished(c, _die_once, [str(marker)], "die"))
    assert marker.read_text() == "died"
    assert len(got) == 1 and got[0][0] == 0 and got[0][2] is None and isinstance(got[0][1], int)


def test_rows_survive_a_crash_before_the_merge(tmp_path):
    """Rows flushed as part files count as finished even when runs.parquet was lost (a crash
    between the part and the merge); a part cut off mid-write (a .tmp) is ignored."""
    from hla_mj.experiments.campaign import RunStore
    camp = _camp(runs=3)
    st = RunStore(tmp_path, camp)
    for i in (0, 1):
        st.add({"run_id": i, "point": 0, "sample": i, "status": "ok", "reason": "", "notes": "",
                "peak_pitch_deg": 0.1 * i, "wall_s": 1.0, "sim_s": 1.0, "worker": "w",
                **camp.plan()[i].inputs})
        st.flush()
    (tmp_path / "runs.parquet").unlink()
    (tmp_path / "parts" / "part-000009.tmp").write_bytes(b"cut off")
    again = RunStore(tmp_path, camp)
    assert again.finished() == {0, 1}
    assert again.rows[1]["peak_pitch_deg"] == pytest.approx(0.1)


def test_amended_rows_reach_the_parts_at_the_merge(tmp_path):
    """Regression (a row's writing cost is known after its part file was written): an
    amended row is in the next runs.parquet, and the final compaction rewrites the part it
    was in, so a resume (parts win over runs.parquet) keeps the value."""
    import pyarrow.parquet as pq

    from hla_mj.experiments.campaign import RunStore
    camp = _camp(runs=2)
    st = RunStore(tmp_path, camp)
    st.add({"run_id": 0, "point": 0, "sample": 0, "status": "ok", "reason": "", "notes": "", "wall_s": 1.0,
            "sim_s": 1.0, "worker": "w", **camp.plan()[0].inputs})
    st.flush()
    st.amend([0], cost_writing_s=0.25)
    st.flush(compact=True)
    parts = sorted((tmp_path / "parts").glob("part-*.parquet"))
    assert len(parts) == 1 and pq.read_table(parts[0]).to_pylist()[0]["cost_writing_s"] == 0.25
    assert RunStore(tmp_path, camp).rows[0]["cost_writing_s"] == 0.25


def test_event_time_metric_reads_the_event_log(client, tmp_path):
    """event_time with event = "release" is the time the run logged the sling's release (the
    payload_release experiment, hover, slung): the swept release time, to the step."""
    t = {"campaign": {"name": "ev", "experiment": "payload_release.toml"},
         "set": {"experiment.duration_s": 0.8, "record.rate_hz": 10.0, "record.channels": ["basic"]},
         "sweep": {"events.0.at_s": [0.2, 0.5]},
         "outputs": {"release_s": {"kind": "event_time", "event": "release"},
                     "liftoff_s": {"kind": "event_time", "event": "liftoff"}}}
    run_campaign(campaign_from_dict(t, base_dir=EXPERIMENTS), tmp_path, client=client, summary=False)
    df = _rows(tmp_path)
    assert list(df["status"]) == ["ok", "ok"], list(df["reason"])
    assert df["release_s"].to_numpy() == pytest.approx([0.2, 0.5], abs=0.011)
    assert df["liftoff_s"].isna().all()          # the container hangs in the air: no lift-off


def test_summary_field_metric():
    """A summary metric reads a number at a dotted field of the run summary (a moored run's
    mooring.peak_mast_load_lb), a flag as 1/0; a missing field names the closest one."""
    from types import SimpleNamespace
    from hla_mj.experiments.campaign import metric_value
    from hla_mj.experiments.campaign.metrics import metric_from_table
    res = SimpleNamespace(summary={"mooring": {"peak_mast_load_lb": 17304.1, "broke": True}})
    load = metric_from_table("load_lb", {"kind": "summary", "field": "mooring.peak_mast_load_lb"})
    broke = metric_from_table("broke", {"kind": "summary", "field": "mooring.broke"})
    assert metric_value(load, res) == 17304.1 and metric_value(broke, res) == 1.0
    bad = metric_from_table("x", {"kind": "summary", "field": "mooring.peak_mast_lod_lb"})
    with pytest.raises(ParameterError, match="did you mean 'peak_mast_load_lb'"):
        metric_value(bad, res)


def test_mode_metric_and_vehicle_override(client, tmp_path):
    """A mode metric trims and linearizes the run's own vehicle: a larger tail (vehicle
    override by dotted path) damps the pitch mode more; a campaign of mode metrics only
    does not simulate (no sim time)."""
    t = {"campaign": {"name": "modes", "experiment": "fig8_open_loop.toml"},
         "sweep": {"vehicle.overrides.tail.total_area_ft2": [1500.0, 3500.0]},
         "outputs": {"pitch_zeta": {"kind": "mode", "mode": "pitch", "quantity": "zeta"}}}
    camp = campaign_from_dict(t, base_dir=EXPERIMENTS)
    assert not camp.simulates
    run_campaign(camp, tmp_path, client=client)
    df = _rows(tmp_path)
    assert list(df["status"]) == ["ok", "ok"]
    assert df["sim_s"].isna().all()
    assert df.loc[1, "pitch_zeta"] > df.loc[0, "pitch_zeta"] > 0
    assert "Trade table" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "fig_trade_pitch_zeta.png").is_file()


def test_two_parameter_sweep_gives_a_trade_map(client, tmp_path):
    """Tail area by c.g. height (mode metrics only, no simulation): a map figure of each
    metric, and a lower c.g. (larger cg_below_cv_ft) raises the pitch frequency."""
    t = {"campaign": {"name": "map", "experiment": "fig8_open_loop.toml"},
         "sweep": {"vehicle.overrides.tail.total_area_ft2": [2000.0, 3000.0],
                   "vehicle.overrides.hull.cg_below_cv_ft": [20.0, 33.8]},
         "outputs": {"pitch_omega_rad_s": {"kind": "mode", "mode": "pitch", "quantity": "omega_rad_s"}}}
    run_campaign(campaign_from_dict(t, base_dir=EXPERIMENTS), tmp_path, client=client)
    df = _rows(tmp_path)
    assert list(df["status"]) == ["ok"] * 4
    low, high = (df[df["vehicle.overrides.hull.cg_below_cv_ft"] == h]["pitch_omega_rad_s"].to_numpy()
                 for h in (20.0, 33.8))
    assert (high > low).all()
    assert (tmp_path / "fig_map_pitch_omega_rad_s.png").is_file()


@pytest.mark.parametrize("change, message", [
    (lambda t: t["campaign"].update(experimnt="x.toml"), r"campaign: unknown key\(s\) 'experimnt' "
                                                          r"\(did you mean 'experiment'\?\)"),
    (lambda t: t.update(sweeps={}), r"did you mean 'sweep'"),
    (lambda t: t["monte_carlo"]["draw"]["gusts.0.peak_ft_s"].update(high_ft_s=math.inf),
     r"monte_carlo.draw.'gusts.0.peak_ft_s'.high_ft_s: expected a finite number"),
    (lambda t: t["monte_carlo"]["draw"]["gusts.0.peak_ft_s"].update(low_ft_s=9.0),
     r"monte_carlo.draw.'gusts.0.peak_ft_s': high \(8\) must exceed low \(9\)"),
    (lambda t: t["monte_carlo"]["draw"]["gusts.0.peak_ft_s"].update(hihg_ft_s=1.0),
     r"did you mean 'high_ft_s'"),
    (lambda t: t["sweep"].update({"trim.speed_ft_s": [44.0, 400.0]}),
     r"sweep.'trim.speed_ft_s' = 400.0: trim.speed_ft_s: 400 is outside the accepted range"),
    (lambda t: t["sweep"].update({"vehicle.overrides.tail.total_area_ftt2": [2000.0]}),
     r"the vehicle file has no 'total_area_ftt2' in tail \(did you mean 'total_area_ft2'\?\)"),
    (lambda t: t["sweep"].update({"vehicle.overrides.tail.total_area_ft2": [-5.0]}),
     r"sweep.'vehicle.overrides.tail.total_area_ft2' = -5.0: tail.total_area_ft2: -5 is outside"),
    (lambda t: t["outputs"].update(p={"kind": "peek", "channel": "theta_deg"}), r"outputs.p.kind: expected one of"),
    (lambda t: t["outputs"].update(p={"kind": "peak", "channel": "theta_dgg"}),
     r"outputs.p: 'theta_dgg' is not a channel .*did you mean 'theta_deg'"),
    (lambda t: t["outputs"].update(e={"kind": "event_time", "event": "release", "threshold": 1.0}),
     r"outputs.e: give event, or channel and threshold, not both"),
    (lambda t: t["monte_carlo"].update(runs=0), r"monte_carlo.runs: expected an integer in \[1, "),
])
def test_bad_input_names_the_field(change, message):
    """Unknown keys get a did-you-mean, numbers must be finite and in range, the message names
    the dotted field (the campaign's own, or the experiment's or the vehicle's behind it)."""
    t = _table()
    change(t)
    with pytest.raises(ParameterError, match=message):
        campaign_from_dict(t, base_dir=EXPERIMENTS)


def test_example_campaigns_load():
    """The example campaign files validate (every sweep value and distribution end)."""
    for f in sorted((ROOT / "examples" / "campaigns").glob("*.toml")):
        camp = load_campaign(f)
        assert camp.n_runs > 1 and camp.metrics


def test_top_level_names():
    """hla_mj.run_campaign and hla_mj.load_campaign are the campaign engine's."""
    import hla_mj
    assert hla_mj.run_campaign is run_campaign and hla_mj.load_campaign is load_campaign


def test_rms_metric_and_mean_interval():
    """Closed forms: the RMS of A sin(w t) about its trim over whole periods is A / sqrt(2)
    (from time_s on); the mean's 95 % interval is mean -+ t_{0.975, n-1} s / sqrt(n) with
    t_{0.975, 9} = 2.262157 (tables)."""
    from types import SimpleNamespace
    from hla_mj.experiments.campaign import metric_value
    from hla_mj.experiments.campaign.metrics import metric_from_table
    from hla_mj.experiments.campaign.statistics import mean_interval
    t = np.linspace(0.0, 20.0, 20001)
    x = 3.0 + 2.0 * np.sin(2 * np.pi * t)
    x[t < 10.0] += 50.0                                   # a start-up transient the average skips
    res = SimpleNamespace(recording={"t_s": t, "theta_deg": x},
                          summary={"channels": {"theta_deg": {"trim": 3.0}}})
    m = metric_from_table("rms_theta_deg", {"kind": "rms", "channel": "theta_deg", "time_s": 10.0})
    assert m.delta
    assert metric_value(m, res) == pytest.approx(2.0 / math.sqrt(2.0), rel=1e-4)
    v = np.arange(10.0)
    lo, hi = mean_interval(v)
    h = 2.262157 * np.std(v, ddof=1) / math.sqrt(10)
    assert (lo, hi) == pytest.approx((4.5 - h, 4.5 + h), rel=1e-6)
    assert all(math.isnan(c) for c in mean_interval([1.0]))
