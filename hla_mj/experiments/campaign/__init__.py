"""Campaigns: many experiments (sweeps, Monte Carlo) on Dask, resumable, with statistics.

A campaign file (TOML, paper units, unit in every key) names a base
experiment file (:mod:`hla_mj.experiments.experiment`) and says how the runs differ
from it: a ``[sweep]`` grid over dotted paths into the experiment, a
``[monte_carlo]`` block of random draws, and the ``[outputs]`` each run
contributes (metrics). :func:`run_campaign` runs it on a Dask cluster (by
default an embedded ``LocalCluster``, one single-threaded worker process a
core) and writes, in the output folder:

* ``runs.parquet``: one row a run (``run_id``, ``point``, ``sample``, every
  input value under its dotted path, ``status`` ``ok`` / ``diverged`` /
  ``failed``, ``reason``, every metric, ``wall_s``, ``sim_s``, ``cpu_s``, ``worker``,
  the run's costs ``cost_build_s``, ``cost_trim_s``, ``cost_setup_s``, ``cost_loop_s`` and its
  split ``cost_stepping_s`` + ``cost_recording_s``, and the engine's, ``cost_scheduling_s``
  and ``cost_writing_s``: :data:`~hla_mj.experiments.campaign.worker.COST_TEXT`, also in the
  file's schema metadata),
  rewritten as runs finish; the rows are first written as part files in
  ``parts/`` (merged into ``runs.parquet`` at the end), so a crash loses at
  most the runs still in flight;
* ``runs/run-NNNNNN.parquet``: the recorded channels of each run, if
  ``histories = true`` (or ``--histories``);
* ``summary.md`` with ``*.png`` beside it: statistics, exceedance
  probabilities, histograms, trade curves and maps (:func:`write_summary`);
* ``campaign.json``: the resolved campaign and its hash. The same command
  on the same folder skips the finished runs; a changed campaign is
  refused unless ``restart``.

Campaign file
-------------
::

    [campaign]
    name = "gust_monte_carlo"
    description = "..."
    experiment = "../experiments/fig8_open_loop.toml"   # relative to this file
    histories = false              # keep each run's time history (runs/)

    [set]                          # fixed changes to the base, every run
    "experiment.duration_s" = 40.0
    "turbulence.severity" = "light"

    [sweep]                        # grid: every combination, in this order
    "controller.enabled" = [false, true]
    "vehicle.overrides.tail.total_area_ft2" = [2000.0, 2520.0, 3000.0]

    [monte_carlo]                  # per sweep point: runs draws
    runs = 100
    seed = 8
    [monte_carlo.draw]
    "gusts.0.peak_ft_s" = { dist = "uniform", low_ft_s = 1.0, high_ft_s = 8.0 }
    "gusts.0.duration_s" = { dist = "normal", mean_s = 4.0, std_s = 1.0, low_s = 1.0 }
    "gusts.0.direction" = { dist = "choice", values = ["down", "up"] }
    "turbulence.seed" = { dist = "seed" }

    [outputs.peak_pitch_deg]       # a metric: its name is its column
    kind = "peak"                  # peak | max | min | rms | value_at | event_time | summary | mode
    channel = "theta_deg"          # peak: largest |change from trim| (delta = false: |value|)
    limit = 2.0                    # exceedance: P(metric > limit) (limit_side = "below": <)

Dotted paths address the experiment file's fields (list elements by
index: ``gusts.0.peak_ft_s``); ``vehicle.overrides.TABLE.KEY`` addresses a
field of the vehicle file (``vehicle.overrides.hull.cg_below_cv_ft``;
``TABLE`` may be dotted, ``payload.sling``), checked against the vehicle
file. The distribution parameters carry the path's unit in their keys
(``low_ft_s``; ``low`` alone is accepted too).

Metric kinds: ``peak`` (``channel``, or ``channels``: each a channel or a
list of channels taken as one vector, the norm of their changes; the
largest over the list), ``max`` / ``min`` (signed extremes; ``delta`` for
the change from trim), ``rms`` (root mean square about the trim value, or of the
value itself with ``delta = false``, from ``time_s`` on, default the whole run; the
statistics give its mean's 95 % Student-t interval over the seeds), ``value_at``
(``time_s``), ``event_time`` (first
time ``|change|`` exceeds ``threshold``, or with ``event = "liftoff"`` the
first time the run logged that event, :mod:`hla_mj.experiments.events`; NaN
if never), ``summary`` (a
number at a dotted ``field`` of the run's ``summary.json``, e.g.
``channels.theta_deg.peak_abs_delta`` or a moored run's
``mooring.peak_mast_load_lb``; a true/false field counts 1/0), ``mode`` (trim and linearize the run's vehicle at its trim condition:
``mode = "pitch"``, ``quantity`` zeta | omega_rad_s | inv_T_1_s | real_1_s |
period_s). A campaign whose metrics are all ``mode`` does not simulate.

Random draws are reproducible whatever the order and the worker count:
draw ``j`` (the ``j``-th ``[monte_carlo.draw]`` entry) of sample ``k`` uses
its own generator seeded by ``numpy.random.SeedSequence(seed,
spawn_key=(k, j))``, the same sample ``k`` at every sweep point (common
random numbers: the open and the closed loop meet the same gusts).

Each run builds its own :class:`~hla_mj.simulation.airship.Airship` in its worker from the
files and its parameters; MuJoCo's force callback is process-global, so a
lock (:data:`~hla_mj.experiments.campaign.worker.SIM_LOCK`) lets one simulation run at a time in a worker process (the
embedded cluster also has one thread a worker).
"""
from __future__ import annotations

from hla_mj.experiments.campaign.engine import as_finished, dask_session, run_campaign
from hla_mj.experiments.campaign.metrics import METRIC_KINDS, Metric, metric_value
from hla_mj.experiments.campaign.spec import (
                                              Campaign,
                                              Distribution,
                                              RunSpec,
                                              campaign_from_dict,
                                              load_campaign,
                                              set_dotted,
)
from hla_mj.experiments.campaign.statistics import describe, exceedance, wilson_interval
from hla_mj.experiments.campaign.store import RunStore
from hla_mj.experiments.campaign.summary import write_summary
from hla_mj.experiments.campaign.worker import SIM_LOCK, STATUSES, execute_run

__all__ = ["Campaign", "Metric", "Distribution", "RunSpec", "RunStore", "load_campaign", "campaign_from_dict",
           "run_campaign", "dask_session", "as_finished", "execute_run", "write_summary", "describe", "exceedance",
           "wilson_interval", "metric_value", "set_dotted", "METRIC_KINDS", "STATUSES", "SIM_LOCK"]
