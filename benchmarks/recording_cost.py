"""Benchmark: cost of recording and of the disturbances, per physics step.

Times 4 s of the unloaded vehicle at the 44 ft/s trim (RK4, dt 0.01 s) with
(a) no recording, (b) the basic channels at 20 Hz, (c) every channel at
20 Hz, (d) every channel at every step, and the wind-field cost of (e) a
tail 1-cos gust and (f) four-point Dryden turbulence, all through
:func:`hla_mj.experiments.experiment.run_experiment`.

    python benchmarks/recording_cost.py

This is a benchmark, not a test: it prints figures and asserts nothing.
"""
from __future__ import annotations

from hla_mj import units
from hla_mj.experiments.experiment import Experiment
from hla_mj.experiments.runner import run_experiment
from hla_mj.atmosphere.turbulence import DrydenTurbulence
from hla_mj.atmosphere.gusts import OneMinusCosineGust


def main() -> None:
    V = 44.0 * units.FT
    T = 4.0
    cases = {
        "no channel beyond t_s, 1 Hz": dict(record_channels=["t_s"], record_rate=1.0),
        "basic, 20 Hz": dict(record_channels=["basic"], record_rate=20.0),
        "all channels, 20 Hz": dict(record_channels=["all"], record_rate=20.0),
        "all channels, every step": dict(record_channels=["all"], record_rate=100.0),
        "basic 20 Hz + tail 1-cos gust": dict(
            record_channels=["basic"], record_rate=20.0,
            disturbances=[OneMinusCosineGust(5 * units.FT, 4.0, applies_to="tail")]),
        "basic 20 Hz + Dryden four-point": dict(
            record_channels=["basic"], record_rate=20.0,
            disturbances=[DrydenTurbulence.from_milspec(300.0, "moderate", spatial="four_point",
                                                        roll_span=31.4)]),
    }
    print(f"{T:g} s of flight, unloaded, 44 ft/s, RK4 dt 0.01 s")
    print(f"{'case':>34} {'wall s':>8} {'ms/step':>9} {'channels':>9}")
    for name, kw in cases.items():
        res = run_experiment(Experiment(trim={"speed": V}, duration=T, **kw), progress=False)
        w = res.summary["wall_time_s"]
        print(f"{name:>34} {w:8.2f} {1e3 * w / res.summary['steps']:9.2f} {len(res.recording.names):9d}")


if __name__ == "__main__":
    main()
