"""matplotlib on the headless Agg backend, imported on first use, the one figure-
finishing tail (title, layout, folder, save, close), labels placed apart, and the check
of a drawn figure's text (:func:`figure_text_problems`).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["pyplot", "save_figure", "annotate_apart", "figure_text_problems", "math_safe_wrap",
           "FIGURE_CHECK_ENV"]

#: If this environment variable names a file, :func:`save_figure` appends to it one JSON
#: line per figure written: ``{"path": ..., "problems": [...]}`` (:func:`figure_text_problems`).
#: The report's tests set it; it costs no draw (the save has drawn the figure).
FIGURE_CHECK_ENV = "HLA_MJ_FIGURE_CHECK"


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
    log = os.environ.get(FIGURE_CHECK_ENV)
    if log:
        with open(log, "a", encoding="utf-8") as f:
            f.write(json.dumps({"path": str(path), "problems": figure_text_problems(fig)}) + "\n")
    plt.close(fig)
    return path


def math_safe_wrap(text: str, width: int = 28) -> str:
    """``text`` over lines of about ``width`` characters, never breaking inside ``$...$``
    (matplotlib reads mathtext line by line: a formula split over two lines prints raw)."""
    import textwrap
    parts = text.split("$")
    for i in range(1, len(parts), 2):                 # inside a formula: no break points
        parts[i] = parts[i].replace(" ", "\x00")
    out = "\n".join(textwrap.wrap("$".join(parts), width, break_long_words=False,
                                   break_on_hyphens=False)) or text
    return out.replace("\x00", " ")


def _text_box(t, renderer):
    """The box of a text's letters (an annotation's leader line left out)."""
    from matplotlib.text import Annotation, Text
    if isinstance(t, Annotation):
        t.update_positions(renderer)
    return Text.get_window_extent(t, renderer)


def _unescaped_dollars(line: str) -> int:
    return line.count("$") - line.count(r"\$")


def figure_text_problems(fig, renderer=None) -> list[str]:
    """What is wrong with a drawn figure's text: a line whose ``$`` do not pair (matplotlib
    then prints the mathtext raw), a formula mathtext cannot parse, a legend entry whose
    line has no finite point, and annotations (``ax.texts``) of one axes whose boxes
    overlap. Each problem one sentence."""
    from matplotlib.mathtext import MathTextParser
    from matplotlib.text import Text
    renderer = renderer or fig.canvas.get_renderer()
    parser = MathTextParser("path")
    out: list[str] = []
    for t in fig.findobj(Text):
        s = t.get_text()
        if not s or not t.get_visible():
            continue
        for line in s.split("\n"):
            n = _unescaped_dollars(line)
            if n % 2:
                out.append(f"raw mathtext (unpaired $) in {s!r}")
            elif n:
                try:
                    parser.parse(line, dpi=72)
                except ValueError as e:
                    out.append(f"mathtext fails in {line!r}: {str(e).splitlines()[0]}")
    for ax in fig.axes:
        if ax.get_legend() is not None:
            for ln in ax.get_lines():
                lab = ln.get_label()
                xy = np.asarray(ln.get_xydata(), dtype=float)
                if lab and not lab.startswith("_") and not np.all(np.isfinite(xy), axis=1).any():
                    out.append(f"legend entry with no points: {lab!r}")
        boxes = [(t.get_text(), _text_box(t, renderer)) for t in ax.texts
                 if t.get_visible() and t.get_text().strip()]
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i][1], boxes[j][1]
                w = min(a.x1, b.x1) - max(a.x0, b.x0)
                h = min(a.y1, b.y1) - max(a.y0, b.y0)
                if w > 0.5 and h > 0.5:
                    out.append(f"annotations overlap in {ax.get_title() or 'an axes'!r}: "
                               f"{boxes[i][0]!r} and {boxes[j][0]!r}")
    return out


_candidates_radii = (5.0, 14.0, 26.0, 40.0, 56.0, 74.0)


def _line_points(ax, step_px: float = 3.0):
    """Display points along every line of ``ax`` (about every ``step_px``): what a label
    should not cover."""
    out = []
    for ln in ax.get_lines():
        xy = ln.get_xydata()
        if ln.get_transform() is not ax.transData or len(xy) == 0:   # axhline/axvline: ignored
            continue
        d = ax.transData.transform(np.asarray(xy, dtype=float))
        d = d[np.all(np.isfinite(d), axis=1)]
        if ln.get_linestyle() in ("None", "none", "", " ") or len(d) < 2:
            out.append(d)
            continue
        for a, b in zip(d[:-1], d[1:]):
            k = max(1, int(np.hypot(*(b - a)) / step_px))
            out.append(a + (b - a) * np.linspace(0.0, 1.0, k + 1)[:, None])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _candidates(radii=_candidates_radii):
    """Offsets (points) around an anchor, nearest first, with the alignment that puts the
    text on that side."""
    for r in radii:
        for ang in (45, -45, 135, -135, 90, -90, 0, 180, 20, -20, 160, -160, 70, -70, 110, -110):
            c, s = math.cos(math.radians(ang)), math.sin(math.radians(ang))
            ha = "left" if c > 0.3 else ("right" if c < -0.3 else "center")
            va = "bottom" if s > 0.3 else ("top" if s < -0.3 else "center")
            yield (r * c, r * s), ha, va, r


def annotate_apart(ax, labels, *, fontsize: float = 7.0, leader_from: float = 14.0):
    """Annotate points of ``ax`` so that no two labels overlap and each stays inside the axes.

    ``labels``: ``(text, (x, y), colour)`` in data coordinates. Each label takes the
    nearest free place around its point (:func:`_candidates`) that covers no line of the
    axes (else, farther out, one that only overlaps no label), with a thin leader line
    when it sits farther than ``leader_from`` points; boxes of the axes' earlier texts
    and of its legend count as taken. Call it after the data and the limits are final
    (the figure is laid out first, so the boxes are those of the saved figure). Returns
    the annotations."""
    fig = ax.figure
    fig.tight_layout()
    ax.get_xlim(), ax.get_ylim()                       # settle the autoscaled limits
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = [_text_box(t, renderer) for t in ax.texts if t.get_visible() and t.get_text()]
    if ax.get_legend() is not None:
        taken.append(ax.get_legend().get_window_extent(renderer))
    pts = _line_points(ax)
    pad = 1.0
    made = []
    for text, xy, colour in labels:
        best = None
        for off, ha, va, r in _candidates():
            kw = {"arrowprops": {"arrowstyle": "-", "color": colour, "lw": 0.5, "shrinkA": 0, "shrinkB": 1}} \
                if r > leader_from else {}
            a = ax.annotate(text, xy, xytext=off, textcoords="offset points", fontsize=fontsize, color=colour,
                            ha=ha, va=va, **kw)
            bb = _text_box(a, renderer)
            inside = bb.x0 >= frame.x0 and bb.x1 <= frame.x1 and bb.y0 >= frame.y0 and bb.y1 <= frame.y1
            free = not any(min(bb.x1, o.x1) - max(bb.x0, o.x0) > -pad and min(bb.y1, o.y1) - max(bb.y0, o.y0) > -pad
                           for o in taken)
            m = 4.0                                    # a marker's half-size, px
            clear = not (pts.size and np.any((pts[:, 0] > bb.x0 - m) & (pts[:, 0] < bb.x1 + m)
                                             & (pts[:, 1] > bb.y0 - m) & (pts[:, 1] < bb.y1 + m)))
            if inside and free and (clear or r >= _candidates_radii[-2]):
                best = (a, bb)
                break
            a.remove()
        if best is None:                               # no free place: the first, as it comes
            a = ax.annotate(text, xy, xytext=(5, 5), textcoords="offset points", fontsize=fontsize, color=colour)
            best = (a, _text_box(a, renderer))
        taken.append(best[1])
        made.append(best[0])
    return made
