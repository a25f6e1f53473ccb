"""``hla-mj bench``: the cost of a physics step, per configuration and force kernel.

Each configuration is trimmed at 44 ft/s (``payload-only`` starts from its
initial state: its hull is fixed; ``moored`` rides at its equilibrium on the mast
in a 30 ft/s wind, at the vehicle file's ground-contact step) and stepped through the public
:meth:`~hla_mj.simulation.airship.Airship.step`, the configurations
interleaved round by round in one process, first on the native route (MuJoCo
calls the compiled callback), then on the Python route (the same compiled
force evaluation called from a Python callback; one route at a time: with a
Python-route vehicle alive the native one is called through the Python dispatcher).
Absolute times on a shared machine move by up to 2x between runs. It prints
figures; it asserts nothing.
"""
from __future__ import annotations

import statistics
import time

from hla_mj.cli import print_result

__all__ = ["register_cli", "measure", "prepare"]


def prepare(config: str, kernel: str, speed_ft_s: float = 44.0, moored_wind_ft_s: float = 30.0):
    """A vehicle of ``config`` on the ``kernel``, trimmed at ``speed_ft_s`` (if its hull is
    free); ``moored``: at its riding equilibrium on the mast in a ``moored_wind_ft_s`` wind."""
    from hla_mj.analysis.trim import trim
    from hla_mj.core import units
    from hla_mj.simulation.airship import Airship
    ship = Airship(config=config, kernel=kernel)
    if config == "moored":
        from hla_mj.analysis.mooring import moored_equilibria
        moored_equilibria(ship, moored_wind_ft_s * units.FT, modes=False).apply()
    elif ship.hull_free:
        trim(ship, speed=speed_ft_s * units.FT).apply(ship)
    return ship


def measure(ships: dict, seconds: float = 2.0, rounds: int = 5, reference_seconds: float = 0.2) -> dict:
    """Interleaved rounds of ``Airship.step`` on each ship.

    Parameters
    ----------
    ships : dict
        Label -> Airship.
    seconds : float
        Simulated seconds a round for compiled-kernel ships.
    rounds : int
    reference_seconds : float
        Simulated seconds a round for reference ships (about 100 times slower).

    Returns
    -------
    dict
        Label -> ``{"us_per_step", "realtime_factor", "rounds"}``: medians over the
        rounds; the real-time factor is simulated seconds per wall-clock second.
    """
    per: dict = {k: [] for k in ships}
    for _ in range(rounds):
        for label, ship in ships.items():
            dt = ship.model.opt.timestep
            n = max(1, int(round((seconds if ship.kernel == "native" else reference_seconds) / dt)))
            start = ship.get_state()
            t0 = time.perf_counter()
            ship.step(n)
            wall = time.perf_counter() - t0
            ship.set_state(start)
            per[label].append(wall / n)
    out = {}
    for label, ts in per.items():
        us = statistics.median(ts) * 1e6
        out[label] = {"us_per_step": us,
                      "realtime_factor": ships[label].model.opt.timestep / (us * 1e-6),
                      "rounds": len(ts)}
    return out


def _cmd_bench(args) -> int:
    configs = args.configs.split(",")
    kernels = ("native", "python") if args.kernel == "both" else (args.kernel,)
    res = {}
    # One kernel at a time: while a reference vehicle is alive MuJoCo's callback is the
    # Python dispatcher, which would put a trampoline in front of the compiled kernel.
    for k in kernels:
        ships = {f"{c}/{k}": prepare(c, k) for c in configs}
        res.update(measure(ships, seconds=args.seconds, rounds=args.rounds))
        for ship in ships.values():
            ship.close()
        del ships
    if not args.json:
        print(f"{'configuration/kernel':28s} {'us/step':>10s} {'x real time':>12s}")
        for label, r in res.items():
            print(f"{label:28s} {r['us_per_step']:10.1f} {r['realtime_factor']:12.1f}")
        return 0
    print_result(res, True)
    return 0


def register_cli(sub) -> None:
    p = sub.add_parser("bench", help="us per physics step and real-time factor, per configuration "
                                     "and force kernel")
    p.add_argument("--configs", default="unloaded,loaded,slung,payload-only,moored",
                   help="comma-separated configurations")
    p.add_argument("--kernel", default="both", choices=("native", "python", "both"),
                   help="route(s) to time: MuJoCo calling the compiled callback, the same evaluation "
                        "called from Python, or both")
    p.add_argument("--seconds", type=float, default=2.0,
                   help="simulated seconds a round (native route; the Python route runs 0.2 s)")
    p.add_argument("--rounds", type=int, default=5, help="interleaved rounds; the figures are their medians")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_bench)
