"""Issue 25: a campaign's per-run costs beyond the stepping cut, the results unchanged.

The throughput itself is a benchmark (``python benchmarks/campaign_throughput.py``); these
tests check that what was cut keeps the results: runs batched into Dask tasks by the stated
rules, a reused model's channel catalogue equal to a fresh one (with and without a
controller), and the model key's memo of the vehicle files following an edit of them.
"""
import shutil

import numpy as np

from hla_mj.experiments.experiment import experiment_from_dict
from hla_mj.experiments.runner import run_experiment


def _task(duration):
    return {"case": {"experiment": {"duration_s": duration}}}


def test_batches_follow_the_stated_limits():
    """Rule check: batches keep the runs' order, hold at most BATCH_RUNS runs, at most
    BATCH_SIM_S simulated seconds (a longer run alone), and at most a quarter of a worker's
    share, so that every worker gets several batches."""
    from hla_mj.experiments.campaign.engine import BATCH_RUNS, BATCH_SIM_S, batches
    got = batches([_task(60.0)] * 100, 2)
    assert [i for b in got for i in b] == list(range(100))
    assert max(len(b) for b in got) == BATCH_RUNS and all(60.0 * len(b) <= BATCH_SIM_S for b in got)
    assert [len(b) for b in batches([_task(60.0)] * 16, 1)] == [4, 4, 4, 4]
    assert [len(b) for b in batches([_task(60.0)] * 16, 2)] == [2] * 8
    assert batches([_task(3600.0), _task(1.0), _task(1.0)], 1) == [[0], [1], [2]]   # cap 1 (3 runs / 4)
    assert [len(b) for b in batches([_task(300.0)] * 40, 1)] == [2] * 20
    assert batches([], 2) == []
    assert batches([{"case": {}}, {"case": {"experiment": {"duration_s": "x"}}}], 1) == [[0], [1]]


def test_reused_model_keeps_a_fresh_catalogue():
    """Regression against fresh builds: one reused model runs closed loop then open loop (its
    catalogue reused, the controller's channels added to a copy): every channel of each run
    (names, units, values) equals a fresh build's, so the open-loop run carries no
    controller channel."""
    from hla_mj.experiments import runner
    base = {"experiment": {"name": "c", "duration_s": 0.3}, "trim": {"speed_ft_s": 44.0},
            "record": {"rate_hz": 20.0, "channels": ["all"]}}
    closed = {**base, "controller": {"enabled": True}}
    fresh = [run_experiment(experiment_from_dict(t), progress=False) for t in (closed, base)]
    runner._MODELS.clear()
    try:
        reused = [run_experiment(experiment_from_dict(t), progress=False, reuse_model=True)
                  for t in (closed, base, closed)]
        assert len(runner._MODELS) == 1
        for r, f in zip(reused, fresh + fresh[:1]):
            assert r.recording.names == f.recording.names and r.recording.units == f.recording.units
            assert np.array_equal(r.recording.values, f.recording.values, equal_nan=True)
        assert len(reused[0].recording.names) > len(reused[1].recording.names)
    finally:
        for _, ship, _ in runner._MODELS.values():
            ship.close()
        runner._MODELS.clear()


def test_model_key_follows_an_edit_of_the_vehicle_files(tmp_path):
    """The model key's memo: the same files give the same key without reading them again;
    an edit of the vehicle file (or of a file in its folder) gives another key."""
    import os

    from hla_mj.experiments import runner
    from hla_mj.vehicle.definition import default_vehicle_path
    src = default_vehicle_path().parent
    folder = tmp_path / src.name
    shutil.copytree(src, folder)
    exp = experiment_from_dict({"experiment": {"name": "k", "duration_s": 0.1}, "trim": {"speed_ft_s": 44.0},
                                "vehicle": {"file": str(folder / "vehicle.toml")}}, base_dir=tmp_path)
    k1 = runner._model_key(exp)
    reads = []
    import hla_mj.vehicle.derive as derive
    orig = derive.resolve_vehicle_file

    def counting(*a, **k):
        reads.append(a[0])
        return orig(*a, **k)
    derive.resolve_vehicle_file = counting
    try:
        assert runner._model_key(exp) == k1 and not reads          # memo: nothing read again
        f = folder / "vehicle.toml"
        f.write_text(f.read_text() + "\n# an edit\n")
        st = f.stat()
        os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
        k2 = runner._model_key(exp)
        assert reads                                                 # read again
        assert k2 != k1                   # the folder's files are hashed byte for byte (as before the memo)
        other = folder / "scene.xml"
        other.write_bytes(other.read_bytes() + b"\n")
        st = other.stat()
        os.utime(other, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
        assert runner._model_key(exp) not in (k1, k2)
    finally:
        derive.resolve_vehicle_file = orig


def test_scheduling_leaves_out_the_wait_for_a_busy_worker():
    """Closed form: a worker's batches of one session ending at 1.0 and starting at 1.25 s
    have 0.25 s of idle time between them (overlapping ones 0); a worker's first batch
    (no previous one, or another session's) takes its client round trip less its task
    time (3.5 - 3.0 = 0.5 s; a round trip below the task time gives 0), never the time
    it waited for a busy worker, which the worker's busy time covers."""
    import math

    from hla_mj.experiments.campaign import worker
    from hla_mj.experiments.campaign.engine import TaskClock, batch_scheduling_s
    s, other = "test-session-a", "test-session-b"
    assert worker._idle_before(s, 0.0) is None
    worker._batch_ended(s, 1.0)
    assert math.isclose(worker._idle_before(s, 1.25), 0.25) and worker._idle_before(s, 0.5) == 0.0
    assert worker._idle_before(other, 1.25) is None and worker._idle_before(None, 1.25) is None
    worker._batch_ended(s, 0.8)                   # a batch of another thread that ended earlier
    assert math.isclose(worker._idle_before(s, 1.25), 0.25)
    c = TaskClock()
    c.submitted(0, t=10.0)
    assert math.isnan(c.round_trip_s(0))
    c.finished(0, t=13.5)
    c.finished(0, t=20.0)                         # a second report (the yield after the callback): ignored
    assert c.round_trip_s(0) == 3.5
    assert batch_scheduling_s(3.0, None, c.round_trip_s(0)) == 0.5
    assert batch_scheduling_s(3.0, 0.25, c.round_trip_s(0)) == 0.25
    assert batch_scheduling_s(4.0, None, 3.5) == 0.0
    for k in (s, other):
        worker._LAST_END.pop(k, None)
