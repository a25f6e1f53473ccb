"""Campaign faults (issue 30): the plan and the options checked before any run, every
name a metric uses resolved first, SIGTERM like Ctrl-C, a corrupt store rebuilt or
refused, a full disk and an unreachable scheduler in one line, listeners on localhost.

Tiny campaigns (2-s Fig. 8 runs at 10 Hz) on an in-process Dask cluster; one test starts
a one-worker LocalCluster (its listeners)."""
import errno
import json
import os
import signal
import time
from pathlib import Path

import pandas as pd
import pytest

from hla_mj.core.validation import ParameterError, ResourceError
from hla_mj.experiments.campaign import campaign_from_dict, run_campaign

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "examples" / "experiments"


def _table(runs=2, outputs=None, sweep=None):
    return {
        "campaign": {"name": "f", "experiment": "fig8_open_loop.toml"},
        "set": {"experiment.duration_s": 2.0, "record.rate_hz": 10.0, "gusts.0.start_s": 0.2,
                "gusts.0.duration_s": 1.5},
        "sweep": sweep or {"trim.speed_ft_s": [44.0]},
        "monte_carlo": {"runs": runs, "seed": 4, "draw": {
            "gusts.0.peak_ft_s": {"dist": "uniform", "low_ft_s": 2.0, "high_ft_s": 8.0}}},
        "outputs": outputs or {"peak_pitch_deg": {"kind": "peak", "channel": "theta_deg"}},
    }


def _camp(**kw):
    return campaign_from_dict(_table(**kw), base_dir=EXPERIMENTS)


@pytest.fixture(scope="module")
def client():
    """An in-process Dask cluster (threads; the campaign's lock runs one simulation at a time)."""
    from distributed import Client
    c = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address="127.0.0.1:0")
    yield c
    c.close()


# ------------------------------------------------------------------ the plan, before any run
def test_plan_size_refused_with_the_figure():
    """Four sweep lists of 200 values (1.6e9 runs; 3.1 GB in 7 s before, drawing the plan)
    and monte_carlo.runs = 1e7 (still drawing after 120 s with --max-runs 1 before) are
    refused while the file is read, the message giving the runs, the grid and the memory."""
    lists = {k: [float(i) for i in range(1, 201)]
             for k in ("gusts.0.duration_s", "gusts.0.start_s", "experiment.duration_s", "trim.speed_ft_s")}
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=r"campaign: the plan has 1,600,000,000 runs \(sweep 200 .* x 1 "
                                             r"Monte Carlo run\(s\) each\), needing about .* GiB.*limit is 100,000"):
        campaign_from_dict(_table(runs=1, sweep=lists), base_dir=EXPERIMENTS)
    with pytest.raises(ParameterError, match=r"the plan has 10,000,000 runs"):
        campaign_from_dict(_table(runs=10_000_000), base_dir=EXPERIMENTS)
    assert time.perf_counter() - t0 < 60       # refused before drawing (not a speed check)


@pytest.mark.parametrize("opt,val", [("workers", -1), ("workers", 0), ("max_runs", 0), ("max_runs", -5),
                                     ("workers", 2.5), ("max_runs", True)])
def test_nonsense_options_refused(tmp_path, opt, val):
    """--workers < 1 (-1 hung, 0 meant one a core) and --max-runs < 1 (-5 ran nothing and
    exited 0) are ParameterErrors naming the option, before the output folder is made."""
    with pytest.raises(ParameterError, match=f"--{opt.replace('_', '-')}: expected an integer in \\[1, "):
        run_campaign(_camp(), tmp_path / "out", **{opt: val})
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("metric,match", [
    ({"kind": "mode", "mode": "pich"}, r"outputs.m.mode: no mode 'pich' \(did you mean 'pitch'\?\)"),
    ({"kind": "event_time", "event": "relase"}, r"outputs.m.event: no event 'relase' \(did you mean 'release'\?\)"),
    ({"kind": "summary", "field": "chanels.theta_deg.peak_abs_delta"}, r"no 'chanels' \(did you mean 'channels'"),
    ({"kind": "summary", "field": "channels.theta_deg.peak_abs_delt"}, r"STAT one of .*did you mean 'peak_abs_delta'"),
    ({"kind": "summary", "field": "channels.theta_dg.peak_abs_delta"}, r"'theta_dg' is not a channel.*theta_deg"),
    ({"kind": "summary", "field": "mooring.peak_mast_lod_lb"}, r"did you mean 'peak_mast_load_lb'"),
])
def test_metric_names_resolved_before_the_first_run(metric, match):
    """A misspelled mode, event, summary field or channel in a metric was found only after
    every run had flown (every row failed); now campaign_from_dict refuses it, naming the
    closest name."""
    with pytest.raises(ParameterError, match=match):
        _camp(outputs={"m": metric})


# ------------------------------------------------------------------ the scheduler
@pytest.mark.parametrize("addr", ["tcp//127.0.0.1:9", "tcp://127.0.0.1:99999", "http://x y", "::::"])
def test_malformed_scheduler_address(tmp_path, addr):
    """A malformed --scheduler (a ValueError traceback before): ParameterError naming it."""
    with pytest.raises(ParameterError, match="--scheduler: .* is not a scheduler address"):
        run_campaign(_camp(), tmp_path, scheduler=addr)


def test_unreachable_scheduler_fails_within_the_timeout(tmp_path):
    """tcp://127.0.0.1:9 (nothing listens) failed after 33 s with a traceback; now a
    ResourceError naming the address and the timeout, within it (1 s asked; the bound
    below only proves it did not wait for Dask's own 30 s)."""
    import distributed  # noqa: F401  (its import, slow on a busy machine, is not the wait)
    camp = _camp()
    t0 = time.perf_counter()
    with pytest.raises(ResourceError, match=r"--scheduler: no Dask scheduler answered at tcp://127.0.0.1:9 within 1 s"):
        run_campaign(camp, tmp_path, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0)
    assert time.perf_counter() - t0 < 30


def test_embedded_cluster_listens_on_localhost_only():
    """Every listening socket of the embedded cluster (scheduler, worker, dashboard, in
    this process and the worker's) is on 127.0.0.1 (the dashboard bound 0.0.0.0 before),
    and the dashboard's address is announced."""
    import psutil

    from hla_mj.experiments.campaign.engine import dask_session
    said = []
    with dask_session(1, announce=said.append):
        me = psutil.Process()
        procs = [me] + me.children(recursive=True)
        socks = [c for p in procs for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    assert socks and all(c.laddr.ip == "127.0.0.1" for c in socks), socks
    assert len(said) == 1 and said[0].startswith("http://127.0.0.1:")


# ------------------------------------------------------------------ signals and the store
def test_sigterm_stops_like_ctrl_c_with_the_rows_written(client, tmp_path, monkeypatch):
    """SIGTERM during a campaign (it killed the campaign with no message, losing the rows
    of its last seconds): KeyboardInterrupt as for Ctrl-C, after the finished rows are in
    runs.parquet; the same call resumes and runs only the rest."""
    from hla_mj.experiments.campaign.store import RunStore
    add = RunStore.add

    def add_then_term(self, row, history=None):
        add(self, row, history)
        if len(self.rows) == 1:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.5)
    monkeypatch.setattr(RunStore, "add", add_then_term)
    camp = _camp(runs=3)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(camp, tmp_path, client=client, summary=False)
    df = pd.read_parquet(tmp_path / "runs.parquet")
    assert len(df) >= 1 and set(df["status"]) == {"ok"}
    monkeypatch.setattr(RunStore, "add", add)
    rep = run_campaign(camp, tmp_path, client=client, summary=False)
    assert rep["skipped"] == len(df) and rep["ran"] == 3 - len(df) and rep["remaining"] == 0


def _finished(client, out):
    camp = _camp(runs=2)
    run_campaign(camp, out, client=client, summary=False)
    return camp


def test_corrupt_runs_parquet_rebuilt_from_parts_or_refused(client, tmp_path):
    """A corrupt runs.parquet was dropped in silence on resume (every run ran again): now
    it is rebuilt from the part files (which hold every row after compaction), said in
    the result's warnings, no run repeated; with the parts gone too it is refused."""
    camp = _finished(client, tmp_path)
    good = pd.read_parquet(tmp_path / "runs.parquet").sort_values("run_id").reset_index(drop=True)
    (tmp_path / "runs.parquet").write_bytes(b"PAR1 not a parquet file")
    rep = run_campaign(camp, tmp_path, client=client, summary=False)
    assert rep["ran"] == 0 and rep["skipped"] == 2
    assert any("runs.parquet could not be read" in w and "rebuilt" in w for w in rep["warnings"])
    again = pd.read_parquet(tmp_path / "runs.parquet").sort_values("run_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(again[good.columns], good)
    (tmp_path / "runs.parquet").write_bytes(b"garbage")
    for p in (tmp_path / "parts").glob("*"):
        p.unlink()
    with pytest.raises(ParameterError, match="runs.parquet: cannot be read .* cannot be recovered.*--restart"):
        run_campaign(camp, tmp_path, client=client, summary=False)


def test_campaign_folder_errors_are_parameter_errors(tmp_path):
    """A corrupt campaign.json (JSONDecodeError traceback before), an --out that is a file
    (FileExistsError) and a read-only --out (PermissionError): ParameterError naming the
    path, before any run (exit 2 on the command line)."""
    camp = _camp()
    out = tmp_path / "c"
    out.mkdir()
    (out / "campaign.json").write_text("{ not json")
    with pytest.raises(ParameterError, match="campaign.json: not a readable campaign record.*--restart"):
        run_campaign(camp, out)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="--out: .*file is a file"):
        run_campaign(camp, tmp_path / "file")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.geteuid() == 0:       # root writes anywhere: make the probe fail as a read-only disk would
            import tempfile
            real = tempfile.mkstemp

            def refuse(*a, **k):
                if Path(k.get("dir", "")) == ro:
                    raise PermissionError(errno.EACCES, "Permission denied")
                return real(*a, **k)
            tempfile.mkstemp = refuse
        with pytest.raises(ParameterError, match=r"--out: folder .*ro is not writable \(Permission denied\)"):
            run_campaign(camp, ro)
    finally:
        if os.geteuid() == 0:
            tempfile.mkstemp = real
        ro.chmod(0o755)


def test_full_disk_is_one_error_and_removes_partial_files(client, tmp_path, monkeypatch):
    """A full disk (a 256 KiB tmpfs gave an OSError traceback): ENOSPC injected into the
    Parquet writer at the first flush is a ResourceError in one sentence, no .tmp file is
    left, and the campaign resumes afterwards with nothing lost."""
    import pyarrow.parquet as pq
    real = pq.write_table

    def full(table, where, *a, **k):
        Path(where).write_bytes(b"partial")          # what a writer leaves when the disk fills
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(pq, "write_table", full)
    camp = _camp(runs=2)
    with pytest.raises(ResourceError, match=r"out: cannot write the campaign's results .*No space left on device"):
        run_campaign(camp, tmp_path, client=client, summary=False)
    assert not list(tmp_path.rglob("*.tmp"))
    monkeypatch.setattr(pq, "write_table", real)
    rep = run_campaign(camp, tmp_path, client=client, summary=False)
    assert rep["remaining"] == 0


def test_simulate_full_disk_leaves_no_tmp_and_no_lie(tmp_path, monkeypatch):
    """simulate on a full disk left .data.parquet.tmp and a summary saying the run was
    killed: now a ResourceError, the partial file removed, the summary saying the
    products could not be written (or no summary at all)."""
    from hla_mj.experiments.recorder import PartWriter
    from hla_mj.experiments.runner import run_experiment
    real = PartWriter.finish

    def full(self, *a, **k):
        (self.folder / ".data.parquet.tmp").write_bytes(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device", str(self.folder / ".data.parquet.tmp"))
    monkeypatch.setattr(PartWriter, "finish", full)
    exp = {"experiment": {"name": "d", "duration_s": 0.5}, "trim": {"speed_ft_s": 44.0},
           "record": {"rate_hz": 10.0, "channels": ["basic"]}}
    with pytest.raises(ResourceError, match="out: cannot write the run's products .*No space left on device"):
        run_experiment(exp, tmp_path / "run")
    assert not list((tmp_path / "run").rglob("*.tmp"))
    s = tmp_path / "run" / "summary.json"
    if s.exists():
        assert "could not be written" in json.loads(s.read_text())["stop_reason"]
    monkeypatch.setattr(PartWriter, "finish", real)


def test_cli_exit_status_4_when_the_scheduler_does_not_answer(tmp_path, capsys):
    """The README's exit-code table, row 4, through the command line (not only the
    library's ResourceError): ``hla-mj campaign ... --scheduler tcp://127.0.0.1:9
    --connect-timeout 1`` returns 4 with one line on stderr naming the option, and writes
    no result rows (the folder holds the plan, so that the same command resumes)."""
    from hla_mj.cli import EXIT_RESOURCE, main
    import distributed  # noqa: F401  (its import is not the wait)
    out = tmp_path / "out"
    rc = main(["campaign", "gust_monte_carlo", "--out", str(out), "--scheduler",
               "tcp://127.0.0.1:9", "--connect-timeout", "1", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == EXIT_RESOURCE == 4
    assert len(err) == 1 and err[0].startswith("hla-mj campaign: error: --scheduler:"), err
    import pandas as pd
    assert len(pd.read_parquet(out / "runs.parquet")) == 0
