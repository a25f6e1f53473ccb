"""Every example script runs from outside the source tree (issue 17).

Each script is copied into an empty temporary folder and run there with that folder
as the working directory, importing the package under test (the one this test
imported); nothing may be looked up next to the script or in a source-tree models/.
The slow ones take ``--quick`` (shorter runs of the same code).
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hla_mj

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
# One worker runs this file (pytest-xdist --dist loadgroup): its module fixture starts every
# example script as a subprocess, once.
pytestmark = pytest.mark.xdist_group("examples")
RUNS = {
    "fig2_aerodynamics.py": (["out.png"], ["out.png"]),
    "rotor_vs_airspeed.py": (["rotor.png"], ["rotor.png"]),
    "fig7_slung.py": (["o7", "--quick"], ["o7/fig7_slung.png", "o7/fig7_slung_lateral.png"]),
    "fig8_overlay.py": (["--out", "o8", "--quick"], ["o8/fig8.png"]),
    "slung_accelerate.py": (["--out", "oa", "--quick"], ["oa/summary.json", "oa/plots/accelerate.png"]),
}


def test_every_example_is_covered():
    """The table above lists every script in examples/."""
    assert sorted(p.name for p in EXAMPLES.glob("*.py") if p.name != "__init__.py") == sorted(RUNS)


@pytest.fixture(scope="module")
def started(tmp_path_factory):
    """All scripts started at once (they are independent), each in its own empty folder."""
    env = {**os.environ, "PYTHONPATH": str(Path(hla_mj.__file__).resolve().parent.parent), "MPLBACKEND": "Agg"}
    procs = {}
    for script, (args, _) in RUNS.items():
        d = tmp_path_factory.mktemp(script.removesuffix(".py"))
        shutil.copyfile(EXAMPLES / script, d / script)
        procs[script] = (d, subprocess.Popen([sys.executable, script, *args], cwd=d, env=env,
                                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    yield procs
    for _, p in procs.values():
        if p.poll() is None:
            p.kill()


@pytest.mark.parametrize("script", sorted(RUNS))
def test_example_runs_outside_source_tree(script, started):
    """Regression: the script exits 0 in an empty folder and writes its figures there."""
    d, proc = started[script]
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    for o in RUNS[script][1]:
        assert (d / o).stat().st_size > 1000, o
