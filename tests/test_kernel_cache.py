"""The compiled kernel's first use says what it does, and what one process compiles the next
loads (issue 29: the first `hla-mj info` after `reproduce` compiled for 50 s, silently).

A tiny numba module stands in for the kernel (its compile takes a second, not the kernel's
20 s): compiled in one process, it is announced; a second process finds numba's cache valid
and prints nothing. The kernel's own cache, as the suite has loaded it, is found valid by the
same check.
"""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_MODULE = textwrap.dedent('''
    from numba import njit
    from hla_mj.simulation.kernel_cache import compile_notice
    _notice = compile_notice(__file__, "the test function")

    @njit("float64(float64)", cache=True)
    def f(x):
        return 2.0 * x

    _notice.done()
    print("hits", sum(f.stats.cache_hits.values()), "misses", sum(f.stats.cache_misses.values()))
''')


def test_first_compile_is_announced_and_the_next_process_loads_it(tmp_path):
    """Regression: a cached numba function compiled for the first time prints "compiling ...
    (once per installation ...)" and the time it took on stderr; a second process (as a command
    after the main job) loads numba's cache: a cache hit, no miss, nothing printed."""
    (tmp_path / "tiny_kernel.py").write_text(_MODULE)
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("HLA_MJ_QUIET_COMPILE", None)

    def run():
        return subprocess.run([sys.executable, "-c", "import tiny_kernel"], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=300)
    first, second = run(), run()
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert "hla-mj: compiling the test function (once per installation" in first.stderr
    assert "hla-mj: compiled the test function in" in first.stderr
    assert str(tmp_path / "__pycache__") in first.stderr          # where it is cached
    assert "misses 0" in second.stdout and "hits 1" in second.stdout
    assert second.stderr == ""


def test_kernel_cache_is_found_where_numba_keeps_it():
    """Regression: once the force kernel is loaded (compiled or from the cache), the check
    compile_notice makes finds numba's index for kernel.py valid (the locator, file names and
    source stamp numba uses), so a later command stays silent."""
    from hla_mj.simulation import kernel
    from hla_mj.simulation.kernel_cache import cache_state
    cached, folder = cache_state(kernel.__file__)
    assert cached is True and folder and Path(folder).is_dir()
