"""One LPU rotor against airspeed at fixed collective (hla_mj.forces.rotor).

Usage::

    python examples/rotor_vs_airspeed.py [out.png] [vehicle.toml]

Sweeps the airspeed from 0 to 160 ft/s (level shaft, edgewise flow along
body x, no cyclic, sea level) at the hover collectives of the loaded
(16,500 lb a rotor) and unloaded (6,500 lb) vehicle and plots thrust,
coning and flapping, and the shaft power with its parts. Headless
(matplotlib Agg); writes ``out/rotor_vs_airspeed.png`` (current folder) by default
and prints a few numbers.
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hla_mj import load_vehicle, units  # noqa: E402
from hla_mj.forces.rotor import RotorParams, hover_power, rotor_forces  # noqa: E402


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else Path("out") / "rotor_vs_airspeed.png"
    raw = load_vehicle(argv[2] if len(argv) > 2 else None).toml     # default: the installed BQR
    rp = RotorParams.from_toml(raw["rotor"])
    rho = raw["environment"]["air_density_slug_ft3"] * units.SLUG_FT3

    V_ft = np.linspace(0.0, 160.0, 161)
    v = np.zeros((V_ft.size, 3))
    v[:, 0] = V_ft * units.FT
    cases = {"16,500 lb hover collective": 16500.0, "6,500 lb hover collective": 6500.0}
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    for (label, T_lb), ls in zip(cases.items(), ("-", "--")):
        th, P_h, fm = hover_power(rp, T_lb * units.LBF, rho)
        th = float(th)
        res = {d: rotor_forces(rp, v, np.zeros(3), np.full(V_ft.size, th), 0.0, 0.0, d, rho)
               for d in (1.0, -1.0)}
        L = res[1.0]
        tag = f"{label} ({np.degrees(th):.1f} deg)"
        ax[0].plot(V_ft, L.thrust / units.LBF, "k" + ls, label=tag)
        ax[1].plot(V_ft, np.degrees(L.coning), "C0" + ls, label=f"coning a0, {T_lb:,.0f} lb")
        ax[1].plot(V_ft, np.degrees(L.flap_lon), "C1" + ls, label=f"a1 (aft +), {T_lb:,.0f} lb")
        ax[1].plot(V_ft, np.degrees(L.flap_lat), "C2" + ls, label=f"lateral (right +), CCW, {T_lb:,.0f} lb")
        ax[1].plot(V_ft, np.degrees(res[-1.0].flap_lat), "C3" + ls, lw=1,
                   label=f"lateral, CW, {T_lb:,.0f} lb")
        ax[2].plot(V_ft, L.power / units.HP, "k" + ls, label=f"total, {T_lb:,.0f} lb")
        ax[2].plot(V_ft, L.power_induced / units.HP, "C0" + ls, label="induced")
        ax[2].plot(V_ft, L.power_profile / units.HP, "C1" + ls, label="profile")
        ax[2].plot(V_ft, L.power_parasite / units.HP, "C2" + ls, label="parasite (F . v)")
        i44 = int(np.argmin(abs(V_ft - 44.0)))
        print(f"{label}: collective {np.degrees(th):.2f} deg, hover {float(P_h) / units.HP:.0f} hp "
              f"(FM {float(fm):.3f}); at 44 ft/s thrust {L.thrust[i44] / units.LBF:.0f} lb, "
              f"a1 {np.degrees(L.flap_lon[i44]):.2f} deg, power {L.power[i44] / units.HP:.0f} hp; "
              f"at 160 ft/s thrust {L.thrust[-1] / units.LBF:.0f} lb, "
              f"power {L.power[-1] / units.HP:.0f} hp")
    ax[0].set(title="Rotor thrust at fixed collective", xlabel="airspeed, ft/s", ylabel="thrust, lb")
    ax[1].set(title="Coning and TPP tilt relative to the shaft", xlabel="airspeed, ft/s",
              ylabel="deg")
    ax[2].set(title="Shaft power", xlabel="airspeed, ft/s", ylabel="hp")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"56-ft LPU rotor, level shaft, no cyclic, rho = {rho:.4f} kg/m^3 "
                 f"(tip speed {rp.tip_speed / units.FT:.0f} ft/s)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
