"""A campaign's ``summary.md``: statistics, exceedance, histograms, trade curves and maps."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from hla_mj.experiments.campaign.metrics import Metric
from hla_mj.experiments.campaign.spec import Campaign, _thaw
from hla_mj.experiments.campaign.statistics import describe, exceedance, mean_interval
from hla_mj.experiments.campaign.worker import COST_TEXT, COSTS, STATUSES

__all__ = ["write_summary"]


# ---------------------------------------------------------------------------- summary
def _fmt(v) -> str:
    if isinstance(v, float):
        return "—" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def _group_label(camp: Campaign, row) -> str:
    return ", ".join(f"{p.split('.')[-1]}={_fmt(row[p])}" for p, _ in camp.sweep) or "all runs"


def write_summary(out: str | Path, camp: Campaign) -> Path:
    """Write ``summary.md`` (and its ``fig_*.png``) from the folder's ``runs.parquet``.

    Statistics are over the ``ok`` runs of each sweep point (or over all
    runs without a sweep); exceedance probabilities count diverged runs as
    exceeding and give a 95 % Wilson score interval; failed runs are listed
    with their reasons and counted nowhere else.
    """
    import pandas as pd
    out = Path(out)
    df = pd.read_parquet(out / "runs.parquet")
    for old in out.glob("fig_*.png"):
        old.unlink()
    L = [f"# Campaign {camp.name}", ""]
    if camp.description:
        L += [camp.description, ""]
    n_st = {s: int((df["status"] == s).sum()) for s in STATUSES}
    L += [f"- campaign file: `{camp.path}`", f"- base experiment: `{camp.experiment_path}`",
          f"- hash of the resolved campaign: `{camp.hash()}`",
          f"- runs: {camp.n_runs} planned ({camp.n_points} sweep point(s) x {camp.samples} sample(s)); "
          f"{len(df)} finished: {n_st['ok']} ok, {n_st['diverged']} diverged, {n_st['failed']} failed; "
          f"{camp.n_runs - len(df)} not yet run",
          f"- written {time.strftime('%Y-%m-%d %H:%M:%S %Z')}", ""]
    L += ["## Inputs", ""]
    for p, v in camp.fixed.items():
        L.append(f"- `{p}` = {v!r} (every run)")
    for p, v in camp.sweep:
        L.append(f"- `{p}`: swept over {[_thaw(x) for x in v]}")
    if camp.monte_carlo:
        L.append(f"- Monte Carlo: {camp.samples} sample(s) per sweep point, seed {camp.seed}")
        for p, d in camp.draws:
            L.append(f"  - `{p}`: {d.describe()}")
    L += ["", "## Metrics", ""]
    for m in camp.metrics:
        what = m.description or _metric_text(m)
        L.append(f"- `{m.name}`: {what}" + (f"; limit {m.label()}" if m.limit is not None else ""))
    L.append("")
    ok = df[df["status"] == "ok"]
    groups = _groups(camp, df)
    if camp.samples > 1 or not camp.sweep:
        L += ["## Statistics", "",
              "Over the ok runs of each sweep point; std with n - 1; percentiles by linear interpolation; "
              "the mean's 95 % interval from Student's t.", ""]
        L += ["| point | metric | n | mean | std | min | p5 | p50 | p95 | max | 95 % interval of the mean |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
        for label, g in groups:
            gok = g[g["status"] == "ok"]
            for m in camp.metrics:
                x = gok[m.name].to_numpy(dtype=float)
                s = describe(x)
                lo, hi = mean_interval(x)
                L.append(f"| {label} | {m.name} | {s['n']} | " + " | ".join(
                    _fmt(s[k]) for k in ("mean", "std", "min", "p5", "p50", "p95", "max"))
                    + f" | [{_fmt(lo)}, {_fmt(hi)}] |")
        L.append("")
    lim = [m for m in camp.metrics if m.limit is not None]
    if lim:
        L += ["## Exceedance", "",
              "P(metric beyond its limit) over the ok and diverged runs (a diverged run counts as "
              "exceeding); 95 % Wilson score interval.", "",
              "| point | limit | exceeding / runs | P | 95 % interval |", "|---|---|---|---|---|"]
        for label, g in groups:
            nd = int((g["status"] == "diverged").sum())
            for m in lim:
                e = exceedance(m, g.loc[g["status"] == "ok", m.name].to_numpy(dtype=float), nd)
                L.append(f"| {label} | {m.label()} | {e['k']} / {e['n']} | {_fmt(e['p'])} | "
                         f"[{_fmt(e['ci_low'])}, {_fmt(e['ci_high'])}] |")
        L.append("")
    if camp.sweep and camp.samples == 1:
        paths = [p for p, _ in camp.sweep]
        L += ["## Trade table", "", "| run | " + " | ".join(f"`{p}`" for p in paths) + " | status | "
              + " | ".join(m.name for m in camp.metrics) + " |",
              "|---|" + "---|" * (len(paths) + 1 + len(camp.metrics))]
        for _, r in df.sort_values("run_id").iterrows():
            L.append(f"| {r['run_id']} | " + " | ".join(_fmt(r[p]) for p in paths) + f" | {r['status']} | "
                     + " | ".join(_fmt(r[m.name]) for m in camp.metrics) + " |")
        L.append("")
    figs = _figures(out, camp, ok, groups)
    if figs:
        L += ["## Figures", ""] + [f"![{t}]({p.name})" for t, p in figs] + [""]
    L += _costs(df)
    bad = df[df["status"] != "ok"].sort_values("run_id")
    if len(bad):
        L += ["## Runs not ok", "", "| run | status | reason |", "|---|---|---|"]
        for _, r in bad.head(50).iterrows():
            L.append(f"| {r['run_id']} | {r['status']} | {str(r['reason']).replace('|', '/')[:300]} |")
        if len(bad) > 50:
            L.append(f"| ... | | {len(bad) - 50} more in runs.parquet |")
        L.append("")
    path = out / "summary.md"
    path.write_text("\n".join(L))
    return path


def _cost_columns(df) -> list[tuple[str, str]]:
    """``runs.parquet``'s cost columns in ``df`` (``wall_s``, then ``cost_<name>_s``), each with
    what it measures."""
    cols = [("wall_s", "a run's wall time in its worker (all the run costs and the rest: parsing, metrics)")]
    cols += [(f"cost_{k}_s", COST_TEXT[k]) for k in COSTS]
    return [(c, t) for c, t in cols if c in df.columns]


def _finite(df, c: str) -> np.ndarray:
    """Column ``c``'s finite values (a failed task's runs have no costs)."""
    x = df[c].to_numpy(dtype=float)
    return x[np.isfinite(x)]


def cost_means(df) -> dict[str, float]:
    """Each cost column's mean per run (s) over the rows of ``df`` that have it; NaN where
    none does."""
    out = {}
    for c, _ in _cost_columns(df):
        x = _finite(df, c)
        out[c] = float(x.mean()) if x.size else math.nan
    return out


def _costs(df) -> list[str]:
    """The ``## Costs`` section: each cost column's mean per run and total, over the runs
    that have it (a failed task's runs have none)."""
    cols = _cost_columns(df)
    if not cols:
        return []
    L = ["## Costs", "", "Wall time per run, over the runs that have it (s; `runs.parquet` has each run's).", "",
         "| column | runs | mean per run | total | what |", "|---|---|---|---|---|"]
    for c, t in cols:
        x = _finite(df, c)
        L.append(f"| `{c}` | {x.size} | {_fmt(float(x.mean())) if x.size else '—'} | {_fmt(float(x.sum()))} | {t} |")
    return L + [""]


def _metric_text(m: Metric) -> str:
    ch = ", ".join("|" + " ".join(c) + "|" if isinstance(c, tuple) else c for c in m.channels)
    d = " change from trim" if m.delta else ""
    if m.kind == "peak":
        return f"largest |{ch}|{d}"
    if m.kind in ("max", "min"):
        return f"{'maximum' if m.kind == 'max' else 'minimum'} of {ch}{d}"
    if m.kind == "rms":
        return f"root mean square of {ch}{d}" + (f" from t = {m.time_s:g} s" if m.time_s else "")
    if m.kind == "value_at":
        return f"{ch}{d} at t = {m.time_s:g} s"
    if m.kind == "event_time" and m.event is not None:
        return f"first time of the event {m.event!r}, s"
    if m.kind == "event_time":
        return f"first time |{ch}{d}| > {m.threshold:g}, s"
    if m.kind == "summary":
        return f"summary field {m.field}"
    return f"{m.quantity} of the {m.mode} mode (trimmed and linearized)"


def _groups(camp: Campaign, df):
    if not camp.sweep:
        return [("all runs", df)]
    return [(_group_label(camp, g.iloc[0]), g) for _, g in df.groupby("point", sort=True)]


def _numeric(camp: Campaign, p: str) -> bool:
    vals = dict(camp.sweep)[p]
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)


def _figures(out: Path, camp: Campaign, ok, groups) -> list:
    """Histograms (Monte Carlo) and trade curves or maps (sweeps) of every metric."""
    if not len(ok):
        return []
    from hla_mj.core.plotting import pyplot, save_figure
    plt = pyplot()
    figs = []
    for m in camp.metrics:
        if camp.samples > 1:
            fig, ax = plt.subplots(figsize=(6.4, 4.0))
            allv = ok[m.name].to_numpy(dtype=float)
            allv = allv[np.isfinite(allv)]
            if allv.size:
                bins = np.histogram_bin_edges(allv, bins=min(30, max(5, int(np.sqrt(allv.size)))))
                for label, g in groups[:8]:
                    v = g.loc[g["status"] == "ok", m.name].to_numpy(dtype=float)
                    ax.hist(v[np.isfinite(v)], bins=bins, histtype="step", linewidth=1.5, label=label)
                if m.limit is not None:
                    ax.axvline(m.limit, color="k", linestyle="--", linewidth=1, label=f"limit {m.limit:g}")
                ax.set_xlabel(m.name)
                ax.set_ylabel("runs")
                ax.legend(fontsize=8)
                figs.append((f"histogram of {m.name}", save_figure(plt, fig, out / f"fig_hist_{m.name}.png",
                                                                   suptitle=f"{camp.name}: {m.name}")))
            else:
                plt.close(fig)
        if camp.sweep:
            p = _trade_figure(plt, save_figure, out, camp, ok, m)
            if p is not None:
                figs.append((f"trade of {m.name}", p))
    return figs


def _trade_figure(plt, save_figure, out: Path, camp: Campaign, ok, m: Metric):
    num = [p for p, _ in camp.sweep if _numeric(camp, p)]
    cat = [p for p, _ in camp.sweep if p not in num]
    mean = ok.groupby([p for p, _ in camp.sweep], dropna=False)[m.name].agg(["mean", "std", "count"]).reset_index()
    if not num or len(num) > 2:
        return None
    combos = [()] if not cat else sorted(set(map(tuple, mean[cat].astype(str).to_numpy())))
    if len(combos) > 8:
        return None
    if len(num) == 1:
        x = num[0]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for c in combos:
            sel = mean if not cat else mean[(mean[cat].astype(str) == list(c)).all(axis=1)]
            sel = sel.sort_values(x)
            lab = ", ".join(f"{p.split('.')[-1]}={v}" for p, v in zip(cat, c)) or None
            yerr = sel["std"].to_numpy() if camp.samples > 1 else None
            ax.errorbar(sel[x].to_numpy(dtype=float), sel["mean"].to_numpy(dtype=float), yerr=yerr,
                        marker="o", capsize=3, label=lab)
        if m.limit is not None:
            ax.axhline(m.limit, color="k", linestyle="--", linewidth=1)
        ax.set_xlabel(x)
        ax.set_ylabel(m.name + (" (mean ± std)" if camp.samples > 1 else ""))
        if cat:
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        return save_figure(plt, fig, out / f"fig_trade_{m.name}.png", suptitle=f"{camp.name}: {m.name}")
    xk, yk = num
    xs = sorted(float(v) for v in dict(camp.sweep)[xk])
    ys = sorted(float(v) for v in dict(camp.sweep)[yk])
    fig, axes = plt.subplots(1, len(combos), figsize=(5.2 * len(combos), 4.2), squeeze=False)
    for ax, c in zip(axes[0], combos):
        sel = mean if not cat else mean[(mean[cat].astype(str) == list(c)).all(axis=1)]
        Z = np.full((len(ys), len(xs)), np.nan)
        for _, r in sel.iterrows():
            Z[ys.index(float(r[yk])), xs.index(float(r[xk]))] = r["mean"]
        im = ax.pcolormesh(_edges(xs), _edges(ys), Z, shading="flat", cmap="viridis")
        zlo, zhi = np.nanmin(Z), np.nanmax(Z)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                if np.isfinite(Z[i, j]):
                    light = zhi > zlo and (Z[i, j] - zlo) / (zhi - zlo) > 0.6   # viridis is light there
                    ax.text(xv, yv, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=8,
                            color="k" if light else "w")
        if len(xs) > 1 and len(ys) > 1 and np.isfinite(Z).sum() >= 4:
            try:
                cs = ax.contour(xs, ys, Z, colors="k", linewidths=0.6, alpha=0.6)
                ax.clabel(cs, fontsize=7)
            except Exception:   # contouring a map with gaps is best-effort
                pass
        ax.set_xlabel(xk)
        ax.set_ylabel(yk)
        if cat:
            ax.set_title(", ".join(f"{p.split('.')[-1]}={v}" for p, v in zip(cat, c)), fontsize=9)
        fig.colorbar(im, ax=ax, label=m.name)
    return save_figure(plt, fig, out / f"fig_map_{m.name}.png", suptitle=f"{camp.name}: {m.name}")


def _edges(v: list) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else np.array([0.95 * v[0], 1.05 * v[0]])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


