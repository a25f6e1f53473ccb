"""Report part beyond the paper (issue 27): the turbulence study the paper's conclusions call
for ("Further studies are needed to determine vehicle response to turbulent environments,
utilizing the four-point-gust model with realistic turbulence inputs and the aerodynamic
interference models").

The closed-loop vehicle, unloaded and slung, at hover and 44 ft/s, in four-point Dryden
turbulence (light and moderate, MIL-F-8785C), with and without the interference models in
the step: the four campaign files that ship with the package
(``turbulence_study_{unloaded,slung}_{hover,44}``), each a sweep of severity x interference
with Monte Carlo seeds. Every run is the campaign's own run function
(:func:`hla_mj.experiments.campaign.worker.execute_run`, the one a Dask worker calls), here
run one after another in the report's process, with fewer seeds than the files' 20 (the
report's ``turbulence_seeds``; ``hla-mj campaign <file>`` runs the full study on Dask).

Statistics:

- each RMS response (and the peak cable tension) as the mean over the seeds with the
  Student-t 95 % interval of that mean (:func:`~hla_mj.experiments.campaign.statistics.mean_interval`);
- the effect of the interference models as the **paired** difference (with - without) over
  the same seeds: the two settings see the same turbulence (common random numbers), so the
  interval of the mean difference is far tighter than the two means' intervals suggest.
"""
from __future__ import annotations

import math

import numpy as np

from hla_mj.paper.formatting import _num

__all__ = ["stage_turbulence_study", "markdown_turbulence_study", "STUDY_CAMPAIGNS", "paired_difference"]

#: The study's campaign files (installed examples), in report order.
STUDY_CAMPAIGNS = ("turbulence_study_unloaded_hover", "turbulence_study_unloaded_44",
                   "turbulence_study_slung_hover", "turbulence_study_slung_44")

_SEVERITY = "turbulence.severity"
_INTERFERENCE = "vehicle.overrides.interference.enabled"
_SEED = "turbulence.seed"


def paired_difference(with_: np.ndarray, without: np.ndarray, level: float = 0.95) -> dict:
    """Mean of the paired differences ``with_ - without`` (same seeds, in the same order),
    its Student-t interval, and the change relative to the mean without.

    Parameters
    ----------
    with_, without : ndarray (n,)
        One response per seed, each setting; pairs with a non-finite member are dropped.

    Returns
    -------
    dict
        ``n``, ``mean``, ``low``, ``high`` (the response's unit) and ``relative`` (the
        mean difference over the mean without), nan for fewer than two pairs.
    """
    from hla_mj.experiments.campaign.statistics import mean_interval
    a = np.asarray(with_, dtype=float)
    b = np.asarray(without, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    d = a[ok] - b[ok]
    lo, hi = mean_interval(d, level)
    n = int(d.size)
    mean = float(d.mean()) if n else math.nan
    base = float(b[ok].mean()) if n else math.nan
    return {"n": n, "mean": mean, "low": lo, "high": hi,
            "relative": mean / base if n and base != 0.0 else math.nan}


def _campaign(name: str, seeds: int, vpath, duration_s: float | None = None):
    """The installed campaign file with ``seeds`` Monte Carlo runs per sweep point, the
    report's vehicle file (when one is given) and, if given, a shorter run (``--quick``)."""
    from hla_mj.experiments.campaign.spec import campaign_from_dict, read_toml
    from hla_mj.experiments.examples import example_path
    p = example_path(name, "campaign")
    d = read_toml(p, "campaign file")
    d.setdefault("monte_carlo", {})["runs"] = int(seeds)
    if vpath is not None:
        d.setdefault("set", {})["vehicle.file"] = str(vpath)
    if duration_s is not None:
        d.setdefault("set", {})["experiment.duration_s"] = float(duration_s)
    return campaign_from_dict(d, base_dir=p.resolve().parent, name_default=p.stem, path=p.resolve(),
                              validate=False)


def _run_all(camp) -> list[dict]:
    """Every run of the campaign's plan, by the campaign's own run function, one after another
    (rows with their inputs)."""
    from hla_mj.experiments.campaign.worker import execute_run
    rows = []
    metrics = list(camp.metrics)
    for r in camp.plan():
        task = {"run_id": r.run_id, "point": r.point, "sample": r.sample, "case": camp.case(r),
                "base_dir": str(camp.base_dir), "metrics": metrics, "simulate": camp.simulates,
                "histories": False}
        row = execute_run(task)["row"]
        rows.append({**{k: v for k, v in r.inputs.items()}, **row})
    return rows


def stage_turbulence_study(out: str, vpath, st: dict) -> dict:
    """Run the four campaigns at the report's seed count; means with intervals per setting
    and the paired effect of interference."""
    seeds = int(st.get("turbulence_seeds", 5))
    duration = st.get("turbulence_duration_s")
    res = {"seeds": seeds, "duration_s": duration, "campaigns": {}}
    for name in STUDY_CAMPAIGNS:
        camp = _campaign(name, seeds, vpath, duration)
        rows = _run_all(camp)
        metrics = [m.name for m in camp.metrics]
        by = {}
        for row in rows:
            by.setdefault((row[_SEVERITY], bool(row[_INTERFERENCE])), []).append(row)
        cases = []
        for sev in dict.fromkeys(r[_SEVERITY] for r in rows):
            off = sorted(by.get((sev, False), []), key=lambda r: r["sample"])
            on = sorted(by.get((sev, True), []), key=lambda r: r["sample"])
            if [r[_SEED] for r in off] != [r[_SEED] for r in on]:
                raise RuntimeError(f"{name}: the two interference settings did not share their seeds")
            from hla_mj.experiments.campaign.statistics import mean_interval
            for m in metrics:
                a = np.array([r[m] if r["status"] == "ok" else math.nan for r in on], float)
                b = np.array([r[m] if r["status"] == "ok" else math.nan for r in off], float)
                lo_b, hi_b = mean_interval(b)
                lo_a, hi_a = mean_interval(a)
                cases.append({"severity": sev, "metric": m,
                              "without": {"mean": float(np.nanmean(b)), "low": lo_b, "high": hi_b},
                              "with": {"mean": float(np.nanmean(a)), "low": lo_a, "high": hi_a},
                              "difference": paired_difference(a, b)})
        res["campaigns"][name] = {
            "description": camp.description, "runs": len(rows),
            "duration_s": float(camp.base["experiment"]["duration_s"]),
            "failed": sum(r["status"] == "failed" for r in rows),
            "diverged": sum(r["status"] == "diverged" for r in rows),
            "metric_descriptions": {m.name: m.description for m in camp.metrics},
            "cases": cases}
    return res


def _g(x, fmt=".4g") -> str:
    return _num(x, fmt, missing="-")


def markdown_turbulence_study(r: dict, a, table) -> None:
    """The report's section (beyond the paper)."""
    p = r.get("turbulence_study")
    if not p:
        return
    a("## Beyond the paper: the turbulence study the paper calls for")
    a("")
    a("The closed-loop vehicle in four-point Dryden turbulence (MIL-F-8785C, light and moderate), "
      "with and without the aerodynamic interference models in the step (`[interference]`: the "
      "hull's potential flow and the rotor wakes). Each row: the mean over "
      f"{p['seeds']} seeds with the 95 % interval of the mean; the effect of interference as the "
      "paired difference over the same seeds (common random numbers) with its 95 % interval. "
      "`hla-mj campaign examples/campaigns/turbulence_study_<case>.toml` runs each with the "
      "files' 20 seeds on Dask.")
    a("")
    for name, c in p["campaigns"].items():
        a(f"**{c['description'].split(', 20 seeds')[0]}** (`{name}`, {c['runs']} runs of "
          f"{c['duration_s']:g} s, {c['failed']} failed, {c['diverged']} diverged)")
        a("")
        rows = []
        for x in c["cases"]:
            w, o, d = x["with"], x["without"], x["difference"]
            rows.append([x["severity"], x["metric"],
                         f"{_g(o['mean'])} [{_g(o['low'])}, {_g(o['high'])}]",
                         f"{_g(w['mean'])} [{_g(w['low'])}, {_g(w['high'])}]",
                         f"{_g(d['mean'])} [{_g(d['low'])}, {_g(d['high'])}]",
                         _g(100.0 * d["relative"], "+.1f") + " %"])
        a(table(["severity", "response", "without interference", "with", "paired difference",
                 "change"], rows))
        a("")
