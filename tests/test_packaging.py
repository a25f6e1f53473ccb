"""The package as a newcomer installs it (issue 29): every import declared, the installed copy
self-contained (examples shipped, commands working from any folder).

The fresh-venv run of the README's own commands is `.ci/run`; these tests check the same
promises inside the suite: a static read of the imports against pyproject.toml, and a wheel
built from this checkout, unpacked outside it and run from another folder.
"""
import ast
import importlib.metadata as md
import json
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _norm(name: str) -> str:
    return name.strip().lower().replace("-", "_").replace(".", "_")


def _declared() -> set[str]:
    """Distributions pyproject.toml declares, with what a declared extra of one adds
    (``dask[distributed]`` declares distributed), read from the installed metadata."""
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    deps = list(proj["dependencies"])
    for extra in proj.get("optional-dependencies", {}).values():
        deps += extra
    out = set()
    for d in deps:
        m = re.match(r"\s*([A-Za-z0-9_.\-]+)\s*(?:\[([^\]]*)\])?", d)
        out.add(_norm(m.group(1)))
        for extra in filter(None, (e.strip() for e in (m.group(2) or "").split(","))):
            for req in md.requires(m.group(1)) or []:
                if re.search(rf"extra\s*==\s*['\"]{re.escape(extra)}['\"]", req):
                    out.add(_norm(re.match(r"[A-Za-z0-9_.\-]+", req).group(0)))
    return out


def _third_party_imports() -> dict[str, str]:
    """Top-level module -> first file importing it, over every module of hla_mj (lazy imports
    inside functions included)."""
    found: dict[str, str] = {}
    for f in sorted((ROOT / "hla_mj").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for n in names:
                top = n.split(".")[0]
                if top not in sys.stdlib_module_names and top not in ("hla_mj", "__future__"):
                    found.setdefault(top, str(f.relative_to(ROOT)))
    return found


def test_every_import_of_the_package_is_declared():
    """Regression (issue 29: pandas was imported by campaign/summary.py and declared nowhere, so a
    fresh venv's campaigns failed): each third-party module the package imports belongs to a
    distribution pyproject.toml declares (dependencies or an extra), read through this
    environment's module -> distribution map."""
    dists = md.packages_distributions()
    declared = _declared()
    missing = {}
    for mod, f in _third_party_imports().items():
        owners = {_norm(d) for d in dists.get(mod, [mod])}
        if not owners & declared:
            missing[mod] = f
    assert not missing, f"imported but not declared in pyproject.toml: {missing}"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A wheel built from this checkout (no network: the test extra's setuptools), unpacked into a
    site folder outside the checkout; a user folder beside it to run from."""
    pytest.importorskip("setuptools", minversion="77")
    tmp = tmp_path_factory.mktemp("installed")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                        "-w", str(tmp / "dist"), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel = next((tmp / "dist").glob("hla_mj-*.whl"))
    site = tmp / "site"
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)
    user = tmp / "user"
    user.mkdir()
    return site, user


def _run(installed, *args, check=True):
    site, user = installed
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, *args], cwd=user, env=env, capture_output=True, text=True, timeout=300)
    if check:
        assert r.returncode == 0, r.stderr[-3000:]
    return r


def test_installed_copy_ships_the_examples_and_runs_from_any_folder(installed):
    """Regression (issue 29: from another folder reproduce failed, payload_release.toml not found;
    the examples were not installed): in the unpacked wheel, run from a folder outside the
    checkout, the package is imported from the copy, the examples are its package data,
    `hla-mj examples` lists them, `examples copy` writes runnable copies (the campaign's relative
    experiment path still points at its experiment), the reproduce stages' examples resolve inside
    the copy, and an installed name works where a file is expected (`vehicle show bqr_260ft`)."""
    site, user = installed
    r = _run(installed, "-c", "import hla_mj, json; from hla_mj.experiments.examples import examples_dir; "
                              "from hla_mj.paper.payload_ops import _example; "
                              "from hla_mj.paper.mooring_section import _example as m; "
                              "from hla_mj.vehicle.definition import models_dir; "
                              "print(json.dumps([hla_mj.__file__, str(examples_dir()), str(models_dir()), "
                              "str(_example('payload_release')), str(m('mooring_wind_shift.toml'))]))")
    paths = json.loads(r.stdout)
    for p in paths:
        assert Path(p).resolve().is_relative_to(site.resolve()), (p, site)
        assert not Path(p).resolve().is_relative_to(ROOT), p
    listing = json.loads(_run(installed, "-m", "hla_mj.cli", "examples", "--json").stdout)
    assert {"fig8_open_loop", "payload_release", "payload_pickup"} <= set(listing["experiments"])
    assert "tail_trade" in listing["campaigns"] and "bqr_260ft" in listing["vehicles"]
    _run(installed, "-m", "hla_mj.cli", "examples", "copy", "mine")
    copied = user / "mine"
    assert (copied / "experiments" / "fig8_open_loop.toml").is_file()
    assert (copied / "fig8_overlay.py").is_file() and not (copied / "__init__.py").exists()
    # the reinforcement-learning examples ship too (issue 28): baselines and the PPO training
    assert (copied / "rl" / "baselines.py").is_file() and (copied / "rl" / "train_ppo.py").is_file()
    camp = tomllib.loads((copied / "campaigns" / "tail_trade.toml").read_text())
    assert (copied / "campaigns" / camp["campaign"]["experiment"]).resolve().is_file()
    again = _run(installed, "-m", "hla_mj.cli", "examples", "copy", "mine", check=False)
    assert again.returncode == 2 and "--overwrite" in again.stderr
    show = _run(installed, "-m", "hla_mj.cli", "vehicle", "show", "bqr_260ft", "--json")
    assert json.loads(show.stdout)["values"]["hull.length_ft"]["value"] == 260
    # The README's paths (examples/experiments/...) from a folder without them resolve to the copy.
    missing = _run(installed, "-m", "hla_mj.cli", "simulate", "no_such_experiment", "--out", "r", check=False)
    assert missing.returncode == 2 and "fig8_open_loop" in missing.stderr and "examples copy" in missing.stderr
