"""The command line as a newcomer meets it (issue 29): closed pipes, "did you mean", units in
every option's help, sweep tables, events as they happen, linearizing beyond the control
limits, output folders of another kind. Each test is a regression of a behaviour the issue
reports (what failed before it)."""
import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from hla_mj.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}


def test_closed_pipe_is_a_quiet_exit():
    """Regression (`hla-mj modes | head` ended in a BrokenPipeError traceback): stdout is a pipe
    whose reader has already gone; the command exits 0 and writes nothing on stderr."""
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([sys.executable, "-m", "hla_mj.cli", "examples"], stdout=w, stderr=subprocess.PIPE,
                           env=_env(), cwd=ROOT, timeout=120)
    finally:
        os.close(w)
    assert p.returncode == 0, p.stderr.decode()
    assert p.stderr.decode() == ""


@pytest.mark.parametrize("argv, hint", [
    (["mode"], "did you mean 'modes'"),
    (["modes", "--sped", "44"], "did you mean --speed"),
    (["trim", "--config", "slnug"], "did you mean 'slung'"),
])
def test_did_you_mean(argv, hint, capsys):
    """Regression (`hla-mj mode`, `--sped 44` got no suggestion): a mistyped subcommand, option or
    choice is a one-line error, exit 2, naming the closest valid spelling."""
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert hint in err and len(err.strip().splitlines()) == 1


#: A unit (or, for integers, what is counted) named in an option's help.
_UNIT = re.compile(r"ft/s|\bft\b|\bdeg\b|\blb\b|\bs\b|\bhp\b|1/s|rad/s|seconds|per deg|"
                   r"processes|\bruns\b|rounds|\bN\b")


def _value_options():
    ap = build_parser()

    def walk(p, path):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for n, sp in a.choices.items():
                    yield from walk(sp, path + [n])
            elif a.option_strings and a.nargs != 0 and not a.choices:
                # a dotted-quad default (campaign --host 127.0.0.1) is an address, not a number
                numeric = a.type in (float, int) or a.metavar == "START:STOP:STEP" \
                    or (isinstance(a.default, str) and re.fullmatch(r"[-\d.:,]+", a.default)
                        and not re.fullmatch(r"\d{1,3}(\.\d{1,3}){3}", a.default))
                if numeric:
                    yield " ".join(path), a
    return list(walk(ap, []))


def test_every_numeric_option_names_its_unit():
    """Regression (--ratios named no unit): every option taking a number, a range or a list of
    numbers says its unit in its help (ft/s, deg, lb, s, ...; an integer says what it counts)."""
    opts = _value_options()
    assert len(opts) > 20
    missing = [f"{cmd} {a.option_strings[-1]}: {a.help}" for cmd, a in opts if not _UNIT.search(a.help or "")]
    assert not missing, missing


def test_moor_sweep_prints_a_table(capsys):
    """Regression (`moor --sweep 0:60:10` printed hundreds of lines of nested text): the text is a
    table, one row a wind speed (with the mast load), then the modes against wind speed; --json
    keeps the structure (one dict a wind speed)."""
    assert main(["moor", "--sweep", "0:30:30"]) == 0
    txt = capsys.readouterr().out
    lines = txt.splitlines()
    assert len(lines) < 30
    assert re.search(r"wind_ft_s\s+converged\s+heading_deg", txt) and "mast_load_total_lb" in txt
    assert re.search(r"^\s+30\s+yes", txt, re.M)
    assert "riding modes against wind speed" in txt and re.search(r"^\s+pitch\s+\[", txt, re.M)


def test_modes_beyond_the_control_limits_refused_or_flagged(capsys):
    """Regression (`modes --speed 250 --json` exited 0 with 11 modes of a trim needing 70.55 deg of
    propeller collective against a 40 deg limit, which trim refuses): refused with exit 2 naming
    the control; with --beyond-limits linearized and flagged in text and JSON."""
    assert main(["modes", "--speed", "250", "--json"]) == 2
    err = capsys.readouterr().err
    assert "control limits" in err and "--beyond-limits" in err
    assert main(["modes", "--speed", "250", "--json", "--beyond-limits"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["beyond_control_limits"] is True
    assert res["controls_beyond_limits_deg"] and all(v < 0 for v in res["controls_beyond_limits_deg"].values())
    assert main(["modes", "--speed", "44", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["beyond_control_limits"] is False


def test_output_folder_of_another_kind_is_refused(tmp_path, capsys):
    """Regression (a campaign into a simulate run's folder, or the reverse, wrote in without a
    word): each command refuses a folder holding another command's output, exit 2, naming what
    it holds; before any work (the folders here hold only the marker files)."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text("{}")
    camp = tmp_path / "camp"
    camp.mkdir()
    (camp / "campaign.json").write_text("{}")
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "report.json").write_text("{}")
    for argv, held in ((["campaign", "tail_trade", "--out", str(run)], "a simulate run"),
                       (["simulate", "fig8_open_loop", "--out", str(camp)], "a campaign"),
                       (["reproduce", "--quick", "--out", str(run)], "a simulate run"),
                       (["simulate", "fig8_open_loop", "--out", str(rep)], "a reproduce report")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert held in err and "give another folder" in err, err
    assert sorted(p.name for p in run.iterdir()) == ["summary.json"]


def test_simulate_prints_events_as_they_happen_and_a_summary_line(tmp_path):
    """Regression (simulate printed no events although summary.json had them): the payload
    pickup, shortened, prints its hook-up and lift-off on stderr while it runs and a one-line
    summary naming them on stdout; the same events as summary.json's."""
    import tomllib
    t = tomllib.loads((ROOT / "examples" / "experiments" / "payload_pickup.toml").read_text())
    t["experiment"]["duration_s"] = 20.0   # lift-off ~14 s
    t["plots"] = []
    f = tmp_path / "pickup.toml"
    import json as _json
    f.write_text(_toml(t))
    p = subprocess.run([sys.executable, "-m", "hla_mj.cli", "simulate", str(f), "--out", str(tmp_path / "r"),
                        "--no-progress"], capture_output=True, text=True, env=_env(), cwd=tmp_path, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    summary = _json.loads((tmp_path / "r" / "summary.json").read_text())
    events = summary["events"]
    assert any(e["event"] == "liftoff" for e in events), events
    for e in events:
        assert re.search(rf"t = +{e['t_s']:.2f} s  {e['event']}", p.stderr), (e, p.stderr)
    last = p.stdout.strip().splitlines()[-1]
    assert last.startswith("payload_pickup: completed") and "liftoff" in last and f"{len(events)} event" in last


def _toml(d, prefix=""):
    """A small TOML writer for the test's experiment (tables, arrays of tables, scalars, lists)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {json.dumps(v)}")
    out = "\n".join(lines) + "\n"
    for k, v in tables:
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out += f"\n[{name}]\n" + _toml(v, name + ".")
        else:
            for x in v:
                out += f"\n[[{name}]]\n" + _toml(x, name + ".")
    return out
