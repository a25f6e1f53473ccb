"""Text mode of the command line reads at a glance; --json stays the full result (issue 17)."""
import json
import re

import pytest

from hla_mj.cli import main
from hla_mj.cli.text import fmt_num, render, sweep_table


def test_fmt_num():
    """Significant figures: 4 by default, whole numbers from 1e4 without exponent, noise as 0."""
    assert fmt_num(4.999999999999999) == "5"
    assert fmt_num(165000.00227478295) == "165000"
    assert fmt_num(0.0123456) == "0.01235"
    assert fmt_num(3e-39, zero=1e-9) == "0"
    assert fmt_num(None) == "-" and fmt_num(7) == "7" and fmt_num(float("nan")) == "nan"


def test_render_tables_and_summaries():
    """Matrices become aligned tables, parallel long arrays one table with the keys as
    headers, other long lists a one-line summary pointing to --json."""
    txt = render({"m": [[1.0, 2.0], [3.0, 4.123456789]], "speeds_ft_s": list(range(10)),
                  "power_hp": [float(i) / 3 for i in range(10)], "big": list(range(100))})
    assert "4.123" in txt and "4.123456789" not in txt
    assert re.search(r"speeds_ft_s\s+power_hp", txt)
    assert "100 values" in txt and "--json" in txt
    assert max(len(line) for line in txt.splitlines()) < 120


def test_info_text_and_json(capsys):
    """info: the control-effectiveness matrices as labelled tables in text, no number with
    more than 7 significant digits; --json is the result dict itself."""
    from hla_mj.analysis.info import vehicle_info
    assert main(["info", "--config", "unloaded"]) == 0
    txt = capsys.readouterr().out
    assert "acceleration matrix:" in txt and "du_dt_ft_s2_per_deg" in txt
    assert not re.search(r"\d\.\d{8,}", txt)
    assert main(["info", "--config", "unloaded", "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    ref = json.loads(json.dumps(vehicle_info(config="unloaded"), default=float))
    assert js.keys() == ref.keys() and js["weight_lb"] == pytest.approx(ref["weight_lb"], rel=1e-12)


def test_sweep_table_summarizes():
    """modes --sweep text: one row a mode, one column a speed, and a pointer to --json."""
    res = {"config": "unloaded", "speeds_ft_s": [0.0, 10.0],
           "modes": [[{"name": "surge", "notation": "(0.01)"}], [{"name": "surge", "notation": "(0.02)"}]]}
    txt = sweep_table(res)
    assert re.search(r"surge\s+\(0.01\)\s+\(0.02\)", txt) and "--json" in txt


def test_help_has_description_example_and_defaults(capsys):
    """Every subcommand's --help has a description and help for each option (defaults shown);
    those of EXAMPLES (all of this issue's) an example; --version prints the package version."""
    import hla_mj
    from hla_mj.cli import EXAMPLES, build_parser
    ap = build_parser()
    sub = next(a for a in ap._actions if a.dest == "command")
    assert {"info", "trim", "power", "modes", "simulate", "reproduce", "vehicle"} <= set(EXAMPLES)
    for name, p in sub.choices.items():
        h = p.format_help()
        assert p.description, name
        assert "example:" in h or name not in EXAMPLES, name
        for a in p._actions:
            if a.option_strings and a.dest != "help":
                assert a.help, f"{name} {a.option_strings}"
    assert "(default: 44.0)" in sub.choices["modes"].format_help()
    with pytest.raises(SystemExit):
        main(["--version"])
    assert hla_mj.__version__ in capsys.readouterr().out
    assert "``" not in ap.format_help()


def test_config_narrows_compare_paper(capsys):
    """modes --compare-paper --config loaded compares Table 2's line b only (the loaded
    vehicle), instead of ignoring --config."""
    assert main(["modes", "--compare-paper", "--config", "loaded"]) == 0
    lines = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()[1:] if ln[:1] in "abcde"]
    assert lines and set(lines) == {"b"}


def test_bench_json_names_each_configuration_and_kernel(capsys):
    """hla-mj bench --json: one entry per configuration and kernel, each with a positive
    us/step and the real-time factor that follows from it and the step (timestep / cost:
    an identity, not a timing; speed itself is measured by benchmarks, never asserted)."""
    assert main(["bench", "--configs", "unloaded,moored", "--kernel", "native", "--seconds", "0.1",
                 "--rounds", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"unloaded/native", "moored/native"}
    for label, r in out.items():
        dt = 0.025 if label.startswith("unloaded") else 0.01       # the vehicle file's steps
        assert r["us_per_step"] > 0.0
        assert r["realtime_factor"] == pytest.approx(dt / (r["us_per_step"] * 1e-6), rel=1e-12)
