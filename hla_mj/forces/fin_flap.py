"""Trailing-edge surfaces on the tail panels: flap effectiveness and the fin mixer (issue 27).

The paper's three fin controls (elevator, rudder, aileron) are commands mixed
onto the panels' trailing-edge surfaces (the example's vee-tail: two
ruddervators). Plain numba functions; SI (rad).

Flap effectiveness
------------------
Thin-airfoil theory of a plain flap of chord fraction ``E = c_f / c``
(Glauert, *The Elements of Aerofoil and Airscrew Theory*, 1926, ch. 8; Abbott &
von Doenhoff, *Theory of Wing Sections*, 1959, sec. 8.5): a deflection
``delta`` shifts the section's zero-lift angle by ``-tau delta``::

    tau = 1 - (theta_h - sin theta_h) / pi,    cos theta_h = 2 E - 1

(``tau = 0`` without a flap, 1 for an all-moving panel, 0.61 at ``E = 0.25``).
Thin-airfoil theory overstates it for real sections, whose boundary layer
thickens on the flap's suction side: the file's ``flap_correction``
``eta_delta`` (DATCOM 6.1.1.1's empirical ratio to theory, 0.7 to 0.9 for
plain flaps of 15 to 40 % chord at small deflection) multiplies it. The panel
then behaves, in attached flow, as if its incidence were raised by::

    delta_alpha = eta_delta tau delta

so the panel's lift slope (the tail model's Helmbold slope with the hull end
plate and the wake efficiency) carries over to the flap: ``dC_L/d delta =
a eta_delta tau``. The surface spans the panel (the three-dimensional flap
span factor is 1). Limits: the mixer clips each surface to the file's
``flap_limit_deg``; beyond about 20 deg a plain flap's effectiveness falls
(DATCOM's ``K'``) and the file's limit keeps it within the linear range.

Mixer
-----
Each panel's surface deflection is ``delta_i = k_e,i delta_e + k_r,i delta_r +
k_a,i delta_a``: a positive panel deflection raises its incidence (the force
along ``-n_i``, the panel normal of :mod:`hla_mj.forces.tail`). Positive
elevator gives a nose-down pitching moment, positive rudder a nose-left
yawing moment, positive aileron a left-wing-down (negative) rolling moment
(the usual aircraft signs). Each ``k`` is the sign (+1, -1 or 0) of that
moment component of a unit deflection of the panel
(:func:`fin_mixing_matrix`). On a two-panel vee the rudder and the aileron
both drive the differential deflection: the three commands span only two
panel deflections (the mixer's rank is the number of panels, at most 3).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["FIN_COMMANDS", "flap_effectiveness", "flap_incidence", "fin_mixing_matrix",
           "fin_deflection", "mix_fins"]

FIN_COMMANDS = ("elevator", "rudder", "aileron")

_jit = njit(cache=True, error_model="numpy")


@_jit
def flap_effectiveness(chord_fraction):
    """Thin-airfoil flap effectiveness ``tau = 1 - (theta_h - sin theta_h) / pi`` for a flap of
    ``chord_fraction`` ``c_f / c`` in [0, 1] (module notes)."""
    e = min(max(chord_fraction, 0.0), 1.0)
    th = math.acos(2.0 * e - 1.0)
    return 1.0 - (th - math.sin(th)) / math.pi


@_jit
def flap_incidence(delta, tau, correction):
    """Equivalent incidence change of a panel, rad: ``correction * tau * delta``."""
    return correction * tau * delta


def fin_mixing_matrix(normals_b, ac_b) -> np.ndarray:
    """The (n_panels, 3) matrix from (elevator, rudder, aileron) to surface deflections.

    Parameters
    ----------
    normals_b : array (n, 3)
        Panel normals ``n_i`` (a positive deflection forces the panel along ``-n_i``).
    ac_b : array (n, 3)
        Panel a.c. positions from the c.v., body axes, m.

    Returns
    -------
    K : ndarray (n, 3)
        Signs: column 0 the sign of the nose-down moment (``-M``), column 1 of the
        nose-left moment (``-N``), column 2 of the negative rolling moment (``-L``),
        of a unit deflection; 0 where that moment is under 1e-6 of the arm.
    """
    n = np.atleast_2d(np.asarray(normals_b, dtype=float))
    r = np.atleast_2d(np.asarray(ac_b, dtype=float))
    M = np.cross(r, -n)                               # (L, M, N) of a unit force along -n
    scale = np.linalg.norm(r, axis=1)[:, None] + 1e-30
    want = np.stack([-M[:, 1], -M[:, 2], -M[:, 0]], axis=1) / scale
    K = np.sign(want)
    K[np.abs(want) < 1e-6] = 0.0
    return K


@_jit
def fin_deflection(K, i, elevator, rudder, aileron, limit):
    """Panel ``i``'s surface deflection ``clip(K[i] . (de, dr, da), -limit, limit)``, rad."""
    d = K[i, 0] * elevator + K[i, 1] * rudder + K[i, 2] * aileron
    return min(max(d, -limit), limit)


@_jit
def mix_fins(K, elevator, rudder, aileron, limit, out):
    """Surface deflections ``out[i] = clip(K[i] . (de, dr, da), -limit, limit)``, rad."""
    for i in range(K.shape[0]):
        out[i] = fin_deflection(K, i, elevator, rudder, aileron, limit)
