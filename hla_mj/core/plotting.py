"""matplotlib on the headless Agg backend, imported on first use, and the one figure-
finishing tail (title, layout, folder, save, close).
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["pyplot", "save_figure"]


def pyplot():
    """matplotlib.pyplot on the headless Agg backend (imported on first use)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(plt, fig, path, *, suptitle: str | None = None, fontsize: float | None = None,
                dpi: int = 130) -> Path:
    """Optional figure title, tight layout; write the PNG (creating its folder) and close."""
    if suptitle:
        fig.suptitle(suptitle, fontsize=fontsize)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
