"""Imported once by the forkserver of ``hla-mj reproduce``'s stage pool (never by hand): what
every stage would otherwise pay in each worker process, paid once before the workers
are forked from it.

* the imports of the stages (MuJoCo, the compiled force kernel's numba cache, scipy,
  python-control, pyarrow, Pillow, imageio-ffmpeg);
* matplotlib on Agg with its font cache loaded and one small figure drawn and saved
  (the first figure of a process pays the font lookup and the text setup, about half
  a second).

Nothing here builds a MuJoCo model (its global callback stays unset) or opens a GL
context, so forking from it is safe. A warm-up that fails is skipped (the stage that
needs the part imports it itself and says what is missing): an exception raised here
would stop the forkserver, and every stage with it.
"""
from __future__ import annotations

import io


def _warm_imports() -> None:
    import hla_mj  # noqa: F401  (first: it sets MUJOCO_GL before MuJoCo is imported)
    import hla_mj.paper.stages  # noqa: F401  (the stages and what they import at the top)
    from hla_mj.experiments import runner  # noqa: F401
    from hla_mj.simulation import kernel  # noqa: F401  (loads the compiled callback)
    for name in ("control", "scipy.linalg", "scipy.optimize", "pyarrow.parquet", "imageio_ffmpeg",
                 "mediapy", "PIL.ImageDraw", "PIL.ImageFont"):
        try:
            __import__(name)
        except ImportError:
            pass


def _warm_matplotlib() -> None:
    from hla_mj.core.plotting import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(2, 2), sharex=True)
    ax[0].plot([0.0, 1.0], [0.0, 1.0], "-", label=r"$\theta_h$")
    ax[0].set_ylabel(r"pitch rate $q_h$, deg/s", fontsize=8)
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("time, s")
    fig.suptitle("warm", fontsize=10)
    fig.tight_layout()
    fig.savefig(io.BytesIO(), format="png", dpi=40)
    plt.close(fig)


for _warm in (_warm_imports, _warm_matplotlib):
    try:
        _warm()
    except Exception:  # an optimisation only; see above
        pass
