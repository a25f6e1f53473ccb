"""Many vehicles advanced in one compiled call: ``n`` physics steps of each, no Python between.

:func:`step_ships` is :meth:`hla_mj.simulation.airship.Airship.step` for a list of vehicles
at once: one numba call (:func:`_step_all`) runs MuJoCo's ``mj_step`` (by symbol,
:mod:`hla_mj.simulation.stepping`) ``n`` times on each vehicle's own ``mjModel`` /
``mjData`` (the forces are the compiled kernel's, MuJoCo's control callback routed by the
model), then ``mj_kinematics``. The checks ``Airship.step`` makes after each step are made
once after the batch, per vehicle: the time reached (MuJoCo resets the state, time
included, when its accelerations blow up), MuJoCo's warning counts, the physical range
(:func:`hla_mj.simulation.limits.out_of_range`), and the turbulence fields kept generated
ahead (:meth:`~hla_mj.simulation.kernel_packing.NativeForces.after_step`; its margin,
4096 rows, is far beyond what a batch of steps reaches). A vehicle that fails a check is
reported, not raised: the caller (a vector environment) ends that vehicle's episode.

The states are bit for bit those of ``Airship.step(n)`` on each vehicle in turn (tested):
the same MuJoCo calls in the same order on the same data. With ``threads`` > 1 the vehicles
are split among that many threads (the compiled call releases the GIL; the kernel routes
each ``mjData`` by its model, as for ``mujoco.rollout``), each vehicle still on one thread,
so the states are the same.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from hla_mj.simulation import limits
from hla_mj.simulation.stepping import as_voidptr, mj_kinematics_c, mj_step_c

__all__ = ["step_ships", "compiled_batch_ready"]


@njit(cache=True, nogil=True)
def _step_all(models, datas, n):        # pragma: no cover (compiled)
    """``n`` MuJoCo steps of each (model, data) address pair, then its kinematics."""
    for i in range(models.size):
        m, d = as_voidptr(models[i]), as_voidptr(datas[i])
        for _ in range(n):
            mj_step_c(m, d)
        mj_kinematics_c(m, d)


def compiled_batch_ready(ship) -> bool:
    """Whether ``ship`` can be stepped by :func:`step_ships`: its forces are the compiled
    kernel's, and nothing needs Python between its steps (a mast's weak link does)."""
    from hla_mj.simulation.stepping import compiled_ready
    return compiled_ready(ship) and not (ship._eq_id >= 0 and ship.weak_link)


_POOL: dict = {}


def _pool(threads: int):
    if threads not in _POOL:
        from concurrent.futures import ThreadPoolExecutor
        _POOL[threads] = ThreadPoolExecutor(threads, thread_name_prefix="hla_mj-step")
    return _POOL[threads]


def step_ships(ships, n: int, threads: int = 1) -> list[str | None]:
    """Advance every ship ``n`` physics steps; returns per ship None, or why it failed.

    Parameters
    ----------
    ships : sequence of Airship
        Kernel-mode vehicles (:func:`compiled_batch_ready`); each keeps its own model.
    n : int
        Physics steps (each ship's own ``opt.timestep``).
    threads : int
        Threads to share the vehicles among (1: the calling thread).

    Returns
    -------
    list
        ``None`` for a ship that completed the steps inside its physical range, else a
        message (MuJoCo warning or state reset, out of range, turbulence field missed).
        A failed ship's state is what MuJoCo left (possibly reset).
    """
    ships = list(ships)
    if n < 1 or not ships:
        return [None] * len(ships)
    bad = [s for s in ships if not compiled_batch_ready(s)]
    if bad:
        raise ValueError("step_ships: a vehicle needs Python between its steps (the Python force route "
                         "or a mast's weak link): step it with Airship.step")
    t0, before = [], []
    for s in ships:
        nat = s._forces
        if nat.wind_stale():
            s.set_wind(s.wind)
        nat.check_ready(s.data.time)
        t0.append((s.data.time, s.model.opt.timestep))
        before.append(s.data.warning.number.copy())
    ma = np.array([s.model._address for s in ships], dtype=np.int64)
    da = np.array([s.data._address for s in ships], dtype=np.int64)
    k = max(1, min(int(threads), len(ships)))
    if k == 1:
        _step_all(ma, da, int(n))
    else:
        parts = np.array_split(np.arange(len(ships)), k)
        for f in [_pool(k).submit(_step_all, ma[p], da[p], int(n)) for p in parts]:
            f.result()
    out: list[str | None] = []
    for s, (t, dt), b in zip(ships, t0, before):
        d = s.data
        msg = None
        warned = limits.new_mujoco_warnings(d, b)
        if warned or abs(d.time - (t + n * dt)) > 0.5 * dt:
            msg = f"MuJoCo warning {', '.join(warned) or 'state reset'} in the steps from t = {t:.3f} s"
        else:
            off = limits.out_of_range(s)
            if off:
                msg = f"left its physical range in the steps from t = {t:.3f} s: {limits.describe(off)}"
            elif s._forces._turb:
                try:
                    s._forces.after_step()
                except Exception as e:          # a turbulence field asked for beyond its rows
                    msg = str(e)
        out.append(msg)
    return out
