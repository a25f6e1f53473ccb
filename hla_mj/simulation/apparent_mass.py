"""The hull's apparent mass in MuJoCo's own mass matrix.

The hull's apparent mass in generalized coordinates is ``A = J_h^T M_A J_h``: on the
hull's free joint (world-frame translation of its origin, the c.v.; body-frame
rotation) ``R diag(m11, m22, m33) R^T`` on the translation and the constant
``diag(i44, i55, i66)`` on the rotation, no coupling between them (M_A is diagonal
about the c.v., :mod:`hla_mj.forces.added_mass`).

The control callback (reference and compiled kernel alike) adds ``A`` into the hull's
block of ``mjData.M`` and re-factorizes it (``mj_factorM``). ``mjcb_control`` runs
after the position stage, where MuJoCo computes ``M`` (``mj_makeM``) and factorizes
it into ``qLD`` (``mj_factorM``), and before ``mj_fwdAcceleration`` and
``mj_fwdConstraint`` (MuJoCo computation chapter, forward dynamics steps 6, 7, 19 to
22). So MuJoCo's smooth acceleration ``(M + A)^-1 qfrc_smooth`` and its constraint
solver, the mast's coupling (an equality) and the ground's contacts alike, with any
solver, work with ``M + A``; the callback writes only the true forces (aerodynamics,
buoyancy, cables, the Kirchhoff velocity terms) to ``qfrc_passive``, with no
``-A qacc`` term. A contact force ``f_c`` then accelerates the ship by
``(M + A)^-1 J_c^T f_c``, exactly (``tests/test_mooring.py``).

What else is derived from ``M`` before the callback: ``mj_projectConstraint``
(position stage) builds ``efc_AR = J M^-1 J^T`` and ``efc_Y`` for the dual solver
(PGS) and for the ``diagexact`` flag, so with those it is called again after the
patch (:func:`needs_projection`); the Newton and CG solvers build their Hessian and
preconditioner, and the island matrices, inside ``mj_fwdConstraint`` from ``d.M`` and
``qLD`` (after the callback). The regularizer ``efc_R`` comes from the model's
``body_invweight0`` (computed with ``M`` alone at compile time), so a contact's
softness is as MuJoCo's compiler scaled it; its reference acceleration (``solref``)
is mass-independent.

The patch is added once per position stage. ``mj_forwardSkip`` with a skipped position
stage (``mjd_transitionFD``'s velocity and control columns) runs the callback again on a
``d.M`` that already holds ``M + A``; the callback keeps the patched entries of the
last patch in ``mjData.userdata`` (:data:`~hla_mj.simulation.kernel_layout.U_M_PATCHED`,
per ``MjData``, so ``mujoco.rollout`` threads and a vehicle switched between kernels
keep it) and adds nothing when ``d.M`` still holds them bit for bit (a recomputed ``M``
differs from them by ``A``).

``M`` is stored as the CSR lower triangle (``m.M_rowadr``, ``M_rownnz``, ``M_colind``).
MuJoCo's *simple body* optimization would store a lone free body's block as its
diagonal only, leaving no room for the off-diagonal ``R M11 R^T`` terms; the hull is
compiled with ``simple="false"`` (:mod:`hla_mj.vehicle.mjcf`) and
:func:`hull_block_index` checks that its block is stored whole. With the hull fixed
(``payload-only``) there is no hull degree of freedom and nothing to add (the
container's own apparent mass is neglected, :mod:`hla_mj.vehicle.ground`).
"""
from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["PATCHED", "hull_block_index", "hull_block_A", "needs_projection"]

#: (row, column) in the hull's 6 x 6 block of the entries ``A`` fills: the lower
#: triangle of the translation, the rotation's diagonal (the 9 patched entries).
PATCHED = ((0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2), (3, 3), (4, 4), (5, 5))


def hull_block_index(m: mujoco.MjModel, dof: int, pairs=PATCHED, missing: int | None = None) -> np.ndarray:
    """Indices in ``mjData.M`` of the :data:`PATCHED` entries (or of ``pairs``) of the block
    of the hull's free joint at ``dof`` (``missing``, if given, for an entry not stored:
    zero by MuJoCo's simple-body storage).

    Raises
    ------
    ValueError
        The block is not stored whole (a *simple* body's diagonal storage).
    """
    out = []
    for i, j in pairs:
        r = dof + i
        adr, nnz = int(m.M_rowadr[r]), int(m.M_rownnz[r])
        hit = np.flatnonzero(m.M_colind[adr:adr + nnz] == dof + j)
        if hit.size != 1 and missing is not None:
            out.append(missing)
            continue
        if hit.size != 1:
            raise ValueError("the hull's mass-matrix block is not stored whole (MuJoCo's simple-body "
                             "optimization): compile the hull body with simple=\"false\"")
        out.append(adr + int(hit[0]))
    return np.array(out, dtype=np.int64)


def hull_block_A(R: np.ndarray, am: np.ndarray) -> np.ndarray:
    """The apparent mass at the :data:`PATCHED` entries: ``R diag(am[:3]) R^T`` (lower
    triangle, summed in the kernel's order) and ``am[3:]``."""
    R = np.asarray(R).reshape(3, 3)
    out = np.empty(9)
    k = 0
    for i, j in PATCHED[:6]:
        out[k] = (R[i, 0] * am[0] * R[j, 0] + R[i, 1] * am[1] * R[j, 1]
                  + R[i, 2] * am[2] * R[j, 2])
        k += 1
    out[6:9] = am[3:6]
    return out


def needs_projection(m: mujoco.MjModel) -> bool:
    """Whether ``mj_projectConstraint`` must run again after the patch: the dual solver
    (PGS) and the ``diagexact`` flag use its ``efc_AR`` / ``efc_Y`` (built from ``M``)."""
    return (m.opt.solver == mujoco.mjtSolver.mjSOL_PGS
            or bool(m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
            or m.opt.noslip_iterations > 0)
