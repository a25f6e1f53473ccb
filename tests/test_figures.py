"""The figures' text: hla_mj.core.plotting's check (raw mathtext, overlapping labels,
empty legend entries), the label placement, the formula-safe wrap, and the figures
that had each fault (closed-form cases built here; the report's own figures are checked
in tests/test_reproduce.py)."""
from types import SimpleNamespace

import numpy as np

from hla_mj.core.plotting import annotate_apart, figure_text_problems, math_safe_wrap, pyplot


def _drawn(fig):
    fig.canvas.draw()
    return fig


def test_checker_finds_each_fault_and_passes_a_clean_figure():
    """A label whose formula is split over two lines (what the old wrap made of fig8's
    rate-of-climb label), two annotations on one spot, and a legend entry without a
    finite point are each reported; the same figure without them reports nothing."""
    plt = pyplot()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="data")
    ax.plot([0, 1], [np.nan, np.nan], label="empty")
    ax.legend()
    ax.set_ylabel("rate of climb $\\dot\nh_{c.g.}$, ft/s")
    ax.annotate("V max 150", (0.5, 0.5))
    ax.annotate("V max 145", (0.5, 0.5))
    probs = figure_text_problems(_drawn(fig))
    plt.close(fig)
    assert any("raw mathtext" in p for p in probs), probs
    assert any("overlap" in p for p in probs), probs
    assert any("no points" in p and "empty" in p for p in probs), probs

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="data")
    ax.legend()
    ax.set_ylabel(math_safe_wrap(r"rate of climb $\dot{h}_\mathrm{c.g.}$, ft/s", 20))
    annotate_apart(ax, [("V max 150", (0.5, 0.5), "k"), ("V max 145", (0.5, 0.5), "k")])
    assert figure_text_problems(_drawn(fig)) == []
    plt.close(fig)


def test_wrap_keeps_formulas_whole():
    """The wrap breaks between words, never inside $...$ (each line pairs its $)."""
    s = r"rate of climb $\dot{h}_\mathrm{c.g.} + x y z$, ft/s and more words here"
    for w in (5, 12, 28):
        lines = math_safe_wrap(s, w).split("\n")
        assert all(ln.count("$") % 2 == 0 for ln in lines), lines
        assert " ".join(lines) == s


def test_labels_apart_and_inside():
    """Ten labels on one point all find places that overlap neither each other nor the
    legend, and stay inside the axes."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot([0, 10], [0, 10], label="line")
    ax.legend(loc="upper left")
    made = annotate_apart(ax, [(f"label {i}", (5.0, 5.0), "k") for i in range(10)])
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    frame = ax.get_window_extent(r)
    for a in made:
        bb = a.get_window_extent(r)
        assert frame.x0 <= bb.x0 and bb.x1 <= frame.x1 and frame.y0 <= bb.y0 and bb.y1 <= frame.y1
    assert figure_text_problems(fig) == []
    plt.close(fig)


def test_moored_modes_legend_lists_only_drawn_curves(tmp_path, monkeypatch):
    """The mooring-modes figure: a root named at one wind speed only (still air's two
    neutral weathervane roots, hidden under the other curves' first point) and a root
    with no value get no legend entry; the curves do (the legend listed
    "weathervane 1 (riding)" and "weathervane 2 (riding)", which showed nothing)."""
    import matplotlib.figure

    from hla_mj.analysis.plots_mooring import plot_moored_modes
    V = np.array([0.0, 30.0, 60.0])
    series = {("pitch", "riding"): [-0.0, -0.05, -0.09], ("weathervane 1", "riding"): [0.0, np.nan, np.nan],
              ("weathervane", "riding"): [np.nan, -0.06, -0.12], ("ghost", "riding"): [np.nan] * 3,
              ("pitch", "head"): [0.0, -0.03, -0.07]}
    sweep = SimpleNamespace(
        speeds_ft_s=V,
        mode_names=lambda which: [n for (n, w) in series if w == which],
        mode_series=lambda n, what, which: np.array(series[(n, which)]) * (1.0 if what == "re" else 0.1))
    legends = []
    real_save = matplotlib.figure.Figure.savefig

    def grab(fig, *a, **k):
        legends.extend(t.get_text() for t in fig.axes[0].get_legend().get_texts())
        return real_save(fig, *a, **k)
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", grab)
    plot_moored_modes(sweep, tmp_path / "m.png")
    assert legends == ["pitch (riding)", "weathervane (riding)", "pitch (head to wind)"], legends
