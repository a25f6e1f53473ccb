"""Issue 25: a long all-channel run streams to disk in bounded memory, and the data stay the same.

The memory figure itself is a benchmark (``python benchmarks/experiment_cost.py --one-hour``
prints the peak resident set of a one-hour all-channel run); these tests check what makes
it bounded without timing or measuring anything: the streamed file is the in-memory
recording bit for bit, the stream writer's file is valid Parquet after every flush (a run
killed outright keeps what it flushed), its schema is pyarrow's own, and numba's cached
code loaded without numba's compiler registries gives the same results.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
RUN = {"experiment": {"name": "m", "duration_s": 15.0}, "trim": {"speed_ft_s": 44.0},
       "gusts": [{"type": "one_minus_cosine", "peak_ft_s": 5.0, "duration_s": 1.0, "start_s": 0.5,
                  "direction": "down"}],
       "record": {"rate_hz": 20.0, "channels": ["all"]}}


def _table(path):
    import pyarrow.parquet as pq
    t = pq.read_table(path)
    return t, (np.column_stack([t.column(n).to_numpy() for n in t.column_names]) if t.num_rows
               else np.zeros((0, len(t.column_names))))


def test_streamed_file_equals_the_in_memory_recording(tmp_path, monkeypatch):
    """Regression against the in-memory path: the same all-channel gust run, once held in
    memory and once streamed to disk a page at a time (the threshold set to 0): the file
    holds the in-memory recording bit for bit (names, units, every row), the summaries'
    per-channel statistics (computed incrementally while streaming) are identical, and the
    streamed run held under a page of rows."""
    import hla_mj.experiments.runner as runner
    from hla_mj.experiments.recorder import Recording
    mem = runner.run_experiment(RUN, progress=False)
    monkeypatch.setattr(runner, "STREAM_ABOVE", 0)
    st = runner.run_experiment(RUN, tmp_path / "s", progress=False)
    assert any("streamed to disk" in w for w in st.summary["warnings"])
    assert st.recording.data.shape[0] <= 256 < mem.recording.n
    back = Recording.load(tmp_path / "s" / "data.parquet")
    assert back.names == mem.recording.names and back.units == mem.recording.units
    assert back.n == mem.recording.n == st.summary["samples"]
    assert np.array_equal(back.values, mem.recording.values, equal_nan=True)
    assert back.meta["run_id"] == st.summary["run_id"]
    assert json.dumps(st.summary["channels"]) == json.dumps(mem.summary["channels"])
    assert not (tmp_path / "s" / "data.parts").exists()


@pytest.mark.parametrize("rows,cols,hint,blocks", [
    (1000, 5, 1000, [7, 300, 1, 692]),         # one group, pages across blocks, a short last page
    (0, 3, 10, []),                            # nothing recorded
    (2600, 40, 3000, [256] * 10 + [40]),       # several groups (small groups below), last one closed up
    (700, 6, 300, [700]),                      # more rows than the hint
])
def test_stream_writer_is_valid_parquet_after_every_flush(tmp_path, monkeypatch, rows, cols, hint, blocks):
    """The stream writer against pyarrow's reader and pyarrow's own file: after every
    write the file in data.parts reads as Parquet with every full page written so far
    (what a run killed outright keeps), and the finished data.parquet holds every row bit
    for bit (NaN and inf too) with the schema, field units and file metadata that
    Recording.save (pyarrow's writer) gives."""
    import hla_mj.core.parquet_stream as ps
    from hla_mj.experiments.recorder import PartWriter, Recording
    monkeypatch.setattr(ps, "GROUP_BYTES", 8 * cols * 512)       # groups of 16 pages at least
    rng = np.random.default_rng(rows)
    data = rng.standard_normal((rows, cols))
    if rows:
        data[0, 0], data[-1, -1] = np.nan, np.inf
    names, units = [f"c{i}_lb" for i in range(cols)], ["lb"] * cols
    desc = {n: f"channel {n}" for n in names}
    w = PartWriter(tmp_path, names, units, hint)
    at = 0
    for k in blocks:
        w.write(data[at:at + k])
        at += k
        t, got = _table(w.path)
        assert at - 256 < t.num_rows <= at and t.num_rows % 256 == 0
        assert np.array_equal(got, data[:t.num_rows], equal_nan=True)
    meta = {"seed": 3, "experiment": {"name": "x"}}
    p = w.finish(meta, desc)
    ref = Recording(names, units, data.copy(), rows, meta, desc).save(tmp_path / "ref.parquet")
    t, got = _table(p)
    tr, _ = _table(ref)
    assert t.num_rows == rows and np.array_equal(got, data, equal_nan=True)
    assert t.schema.equals(tr.schema, check_metadata=True)
    assert t.schema.field("c0_lb").metadata[b"unit"] == b"lb"
    back = Recording.load(p)
    assert back.meta == meta and back.descriptions == desc and back.units == units
    assert not (tmp_path / "data.parts").exists()


def test_arrow_schema_message_reads_as_pyarrows_schema():
    """Independent solution: the hand-written Arrow IPC schema message reads back in
    pyarrow as the schema pyarrow builds (float64 nullable fields, field and schema
    metadata, non-ASCII text, no fields at all)."""
    import pyarrow as pa

    from hla_mj.core.arrow_schema import float64_schema_message
    for names, units, md in ((["t_s", "theta_deg", "ψ_deg"], ["s", "deg", "°"], {"hla_mj": '{"a": 1}', "k": "v"}),
                             ([], [], None), (["x"], ["lb"], {})):
        got = pa.ipc.read_schema(pa.py_buffer(float64_schema_message(names, [{"unit": u} for u in units], md)))
        ref = pa.schema([pa.field(n, pa.float64(), metadata={"unit": u}) for n, u in zip(names, units)],
                        metadata=md or None)
        assert got.equals(ref, check_metadata=True)


def test_run_killed_outright_keeps_a_readable_file(tmp_path):
    """A run killed with SIGKILL (no handler runs) keeps data.parts/part-00000.parquet,
    valid Parquet holding the rows flushed so far, the first of them the trim (t = 0)."""
    exp = tmp_path / "long.toml"
    exp.write_text('[experiment]\nname = "long"\nduration_s = 3000.0\n[trim]\nspeed_ft_s = 44.0\n'
                   '[record]\nrate_hz = 20.0\nchannels = ["all"]\n')
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "hla_mj.cli", "simulate", str(exp), "--out", str(out)],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    part = out / "data.parts" / "part-00000.parquet"
    try:
        t0 = time.monotonic()
        import pyarrow.parquet as pq
        while time.monotonic() - t0 < 120:
            time.sleep(0.5)
            if part.exists() and pq.read_metadata(part).num_rows >= 512:
                break
        else:
            pytest.fail("the run flushed no rows in 120 s")
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    t, got = _table(part)
    assert t.num_rows >= 512 and got[0, t.column_names.index("t_s")] == 0.0
    assert np.all(np.diff(got[:, t.column_names.index("t_s")]) > 0)
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] is False and "data.parts" in s["stop_reason"]


def test_light_cache_loader_gives_the_same_run():
    """numba's cached code loaded without its compiler registries (hla_mj.core.numba_cache_load,
    opt-in HLA_MJ_NUMBA_LIGHT_LOAD=1) against numba's own loader (the default), each in a fresh
    process: the same 0.5-s slung gust run gives bit-identical recorded channels; numba's own
    loader is the one in place unless asked."""
    code = ("import sys, numpy as np, hla_mj\n"
            "from numba.core import caching\n"
            "from hla_mj.experiments.runner import run_experiment\n"
            "r = run_experiment({'experiment': {'name': 'l', 'duration_s': 0.5}, 'vehicle': {'config': 'slung'},"
            " 'trim': {'speed_ft_s': 44.0}, 'gusts': [{'type': 'one_minus_cosine', 'peak_ft_s': 5.0,"
            " 'duration_s': 1.0, 'start_s': 0.2, 'direction': 'down'}],"
            " 'record': {'rate_hz': 20.0, 'channels': ['all']}}, progress=False)\n"
            "np.save(sys.argv[1], r.recording.values)\n"
            "print(caching.Cache.load_overload.__module__)\n")
    outs = {}
    for mode in ("light", "full"):
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        env.pop("HLA_MJ_NUMBA_LIGHT_LOAD", None)
        if mode == "light":
            env["HLA_MJ_NUMBA_LIGHT_LOAD"] = "1"
        f = Path(os.environ.get("TMPDIR", "/tmp")) / f"hla_mj_light_{os.getpid()}_{mode}.npy"
        r = subprocess.run([sys.executable, "-c", code, str(f)], env=env, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        outs[mode] = (np.load(f), r.stdout.strip().splitlines()[-1])
        f.unlink()
    assert outs["light"][1] == "hla_mj.core.numba_cache_load"
    assert outs["full"][1] != "hla_mj.core.numba_cache_load"
    assert np.array_equal(outs["light"][0], outs["full"][0], equal_nan=True)
