"""Apparent mass under an equality constraint: the exact augmented solve.

The unconstrained callback solves ``(M + A) qacc = f`` (``A = J_h^T M_A J_h``, the
hull's apparent mass in generalized coordinates) and writes ``-A qacc`` with the
other forces into ``qfrc_passive``, so that MuJoCo's smooth acceleration
``M^-1 (f - A qacc)`` equals ``qacc``. MuJoCo's constraint solver then adds its
constraint response with ``M^-1`` alone: a force holding the nose on the mast
would accelerate the ship as if it had no apparent mass.

Derivation (for equality rows, e.g. the mast's ball coupling). MuJoCo's
constraint stage (``mj_makeConstraint``, position stage) and its reference
acceleration (``mj_referenceConstraint``, end of the velocity stage) are both
computed before ``mjcb_control`` runs (MuJoCo computation chapter, forward
dynamics steps 9 and 17 against 19; checked by
``tests/test_mooring.py::test_constraint_rows_ready_in_callback``): the rows
``J`` (``efc_J``) and ``aref`` (``efc_aref``) of the current state are known in
the callback. The constrained motion with the augmented mass matrix, the
constraint made hard with MuJoCo's own reference acceleration, is the saddle
point system ::

    [ M + A   J^T ] [  qacc  ]   [  f   ]
    [   J      0  ] [ -lam   ] = [ aref ]

i.e. ``(M + A) qacc = f + J^T lam`` and ``J qacc = aref``; ``lam`` is the
constraint force (for a ``connect``: the world-frame force on the first
object, the hull's fitting). Write ::

    qfrc_passive = qf - A qacc + J^T lam

(``f = qf - qfrc_bias + qfrc_applied``). MuJoCo's smooth acceleration is then
``M^-1 (f - A qacc + J^T lam) = M^-1 (M qacc) = qacc``, which already satisfies
``J qacc = aref``: the soft equality's cost ``(J qacc - aref)^T D (J qacc - aref)/2``
has its minimum there, so MuJoCo's own equality force is zero (up to its
solver tolerance) and its final ``qacc`` is the augmented-mass constrained
solution. ``mjd_transitionFD`` re-runs the callback on every perturbation, so
the linearization sees the same dynamics. The constraint's own dynamics are
those of MuJoCo's reference, ``J qacc = -b J qvel - k r`` (``solref``): fast
roots of the constraint, not flight modes.

Contacts (the ground) stay with MuJoCo's solver: their rows are not in the
solve, so a contact impulse sees ``M`` only, not the apparent mass (and, when a
contact acts, MuJoCo's solver shares the contact's effect with the equality
rows, whose force ``efc_force`` then is added to ``lam`` for the mast load).
This is the one place the apparent mass is inexact: the acceleration a contact
force produces is ``M^-1 J_c^T f_c`` instead of ``(M + A)^-1 J_c^T f_c``, 1.27 times
too large (norm) for the envelope touching the ground with the ship pitched
17 deg nose up on the mast (measured in
``tests/test_mooring.py::test_contact_apparent_mass_error``). A touchdown impulse
is therefore over-effective by up to the ratio of the augmented to the bare mass
in the contact's direction (at most 1.7 for heave of this hull).

This module holds only the linear algebra, so a compiled kernel can port it
unchanged.
"""
from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["augmented_constrained_solve", "equality_rows", "dense_efc_rows"]


def augmented_constrained_solve(MA: np.ndarray, f: np.ndarray, J: np.ndarray,
                                aref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``(M + A) qacc = f + J^T lam``, ``J qacc = aref``.

    Parameters
    ----------
    MA : ndarray (nv, nv)
        The augmented mass matrix ``M + A``, kg and kg m^2 (symmetric positive definite).
    f : ndarray (nv,)
        Generalized force without constraint forces (``qf - qfrc_bias + qfrc_applied``), N / N m.
    J : ndarray (nc, nv)
        Constraint Jacobian rows (``efc_J`` of the equality rows), full row rank.
    aref : ndarray (nc,)
        MuJoCo's reference acceleration of those rows (``efc_aref``).

    Returns
    -------
    qacc : ndarray (nv,)
        The constrained acceleration.
    lam : ndarray (nc,)
        The constraint force (generalized force ``J^T lam``).

    Notes
    -----
    Solved by the Schur complement on the Cholesky factor of ``M + A``:
    ``(J (M+A)^-1 J^T) lam = aref - J (M+A)^-1 f``, then
    ``qacc = (M+A)^-1 (f + J^T lam)``; the same as the saddle point system's solution.
    """
    L = np.linalg.cholesky(MA)
    Y = _chol_solve(L, np.column_stack([f, J.T]))     # (M+A)^-1 [f, J^T]
    a0, Minv_Jt = Y[:, 0], Y[:, 1:]
    S = J @ Minv_Jt
    lam = np.linalg.solve(S, aref - J @ a0)
    return a0 + Minv_Jt @ lam, lam


def _chol_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    Z = np.linalg.solve(L, B)
    return np.linalg.solve(L.T, Z)


def equality_rows(d, eq_id: int) -> np.ndarray:
    """Indices of the constraint rows of equality ``eq_id`` in the current ``efc`` arrays."""
    n = d.nefc
    if n == 0:
        return np.zeros(0, dtype=int)
    return np.flatnonzero((d.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                          & (d.efc_id[:n] == eq_id))


def dense_efc_rows(m, d, rows: np.ndarray) -> np.ndarray:
    """The ``efc_J`` rows ``rows`` as a dense (len(rows), nv) array (dense or sparse Jacobian)."""
    nv = m.nv
    if not mujoco.mj_isSparse(m):
        return d.efc_J[:d.nefc * nv].reshape(d.nefc, nv)[rows]
    out = np.zeros((len(rows), nv))
    for k, i in enumerate(rows):
        adr, nnz = d.efc_J_rowadr[i], d.efc_J_rownnz[i]
        out[k, d.efc_J_colind[adr:adr + nnz]] = d.efc_J[adr:adr + nnz]
    return out
