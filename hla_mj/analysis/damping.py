"""Damping shares: each mode's decay rate split exactly by component.

:func:`damping_shares` splits each root exactly by component: with right
and left eigenvectors ``v``, ``w`` of ``A`` and ``A = sum_k A_k`` (each
component's force derivatives through the augmented mass matrix,
:func:`hla_mj.analysis.linearize.component_jacobians`, plus the inertial,
gravity and buoyancy remainder), ``s = sum_k w^H A_k v / w^H v``. The decay
rate ``-Re s`` of a mode is the sum of the components' contributions
``-Re(w^H A_k v / w^H v)``; a component's share is its contribution over
the total (the rotors' share of the pitch damping is the paper's 70 %).
For a one-degree-of-freedom oscillator this is exactly c/(2m) for the
damper and zero for the spring; in coupled modes it is the effective
damping, stiffness couplings included.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:
    from hla_mj.analysis.modes import ModeSet

__all__ = ["damping_shares"]


# --------------------------------------------------------------------------- damping shares
#: The classical damping derivative of each vehicle mode (its diagonal entry of A).
_DERIVATIVE = {"surge": "u", "heave": "w", "pitch": "q", "roll": "p", "sway-yaw": "r"}


def damping_shares(ms: ModeSet, ship, names: Sequence[str] | None = None) -> ModeSet:
    """Split each mode's decay rate by component (in place; see the module doc).

    Parameters
    ----------
    ms : ModeSet
        From :func:`modes`; its linear model must come from ``ship``.
    ship : Airship
        At the model's operating point.
    names : sequence of str, optional
        Modes to treat (default all non-neutral).

    Returns
    -------
    ModeSet
        The same set; each treated mode gets ``damping_share`` (component ->
        share of ``-Re s``, summing to 1) and ``decay_rate_contribution``
        (component -> 1/s); vehicle modes also ``derivative_share``, the
        components' shares of the classical damping derivative (the
        diagonal entry of A: X_u, Z_w, M_q, L_p, N_r).
    """
    from hla_mj.analysis.linearize import component_jacobians
    lin = ms.lin
    comps = component_jacobians(lin, ship)
    sel = [lin.all_states.index(s) for s in lin.states]
    for m in ms:
        if m.kind == "neutral" or m._left is None or (names is not None and m.name not in names):
            continue
        K = [sel[i] for i in m._kept]
        w, v = m._left, m._right_kept
        den = np.vdot(w, v)
        contrib = {}
        for k, Ak in comps.items():
            lam_k = np.vdot(w, Ak[np.ix_(K, K)] @ v) / den
            contrib[k] = float(-lam_k.real)
        total = -m.eigenvalue.real
        m.decay_rate_contribution = contrib
        m.damping_share = {k: (c / total if total != 0 else float("nan")) for k, c in contrib.items()}
        st = _DERIVATIVE.get(m.name.split(" ")[0] if m.group in ("longitudinal", "lateral") else "")
        if st is not None and st in lin.all_states:
            i = lin.all_states.index(st)
            tot = lin.A_full[i, i]
            m.derivative_share = {"derivative": f"d{st}dot/d{st}", "value_1_s": float(tot),
                                  **{k: float(Ak[i, i] / tot) for k, Ak in comps.items() if tot != 0}}
    return ms
