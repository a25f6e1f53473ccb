"""The linear model's .mat file opened by GNU Octave (an independent reader: not scipy, which
wrote it): ``load`` gives the struct ``model`` with the matrices, the names as cell arrays of
strings and the operating point as a struct, and Octave's ``eig(model.A)`` gives the roots of
the same model written as .npz, to 1e-9. Skipped where Octave is not installed (Debian:
``apt-get install octave``); the issue's "loadable by MATLAB or Octave as a struct"."""
import shutil
import subprocess

import numpy as np
import pytest

from hla_mj.analysis.export import linear_model_record, load_linear_model, save_linear_model

OCTAVE = shutil.which("octave-cli") or shutil.which("octave")

pytestmark = pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed")


@pytest.mark.parametrize("closed", [False, True])
def test_octave_loads_the_struct_and_finds_the_roots(tmp_path, closed):
    rec = linear_model_record("slung", 44.0, closed_loop=closed)
    mat = save_linear_model(rec, tmp_path / "m.mat")
    npz = save_linear_model(rec, tmp_path / "m.npz")
    script = (f'S = load("{mat}"); m = S.model; '
              'assert(isstruct(m) && isstruct(m.operating_point)); '
              'assert(iscellstr(m.state_names) && iscellstr(m.input_names) && iscellstr(m.output_names)); '
              'assert(isequal(size(m.A), [numel(m.state_names), numel(m.state_names)])); '
              'assert(isequal(size(m.B), [numel(m.state_names), numel(m.input_names)])); '
              'assert(isequal(size(m.C), [numel(m.output_names), numel(m.state_names)])); '
              'printf("%s\\n", m.state_names{1}); '
              'e = eig(m.A); printf("%.17g %.17g\\n", [real(e) imag(e)]\');')
    out = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--eval", script], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.strip().splitlines()
    back = load_linear_model(npz)
    assert lines[0] == list(back["state_names"])[0]
    ev = np.array([complex(float(a), float(b)) for a, b in (ln.split() for ln in lines[1:])])
    ref = np.linalg.eigvals(np.asarray(back["A"], dtype=float))
    assert ev.size == ref.size
    # match each root to the nearest (pairs and near-equal roots in any order)
    scale = max(1.0, float(np.max(np.abs(ref))))
    for z in ref:
        k = int(np.argmin(np.abs(ev - z)))
        assert abs(ev[k] - z) <= 1e-9 * scale, (z, ev[k])
        ev = np.delete(ev, k)
