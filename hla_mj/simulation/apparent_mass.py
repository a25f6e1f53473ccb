"""The hull's apparent mass in MuJoCo's own mass matrix.

The vehicle's apparent mass in generalized coordinates is ``A = J_h^T M_A J_h``, with
``M_A`` the 6 x 6 about the c.v. in body axes of every body the hull carries (its own,
the tail panels', the rotor discs', a rigid container's:
:mod:`hla_mj.vehicle.apparent_mass`): on the hull's free joint (world-frame translation
of its origin, the c.v.; body-frame rotation) ``[[R M11 R^T, R M12], [M21 R^T, M22]]``
(:func:`hla_mj.forces.added_mass.generalized_apparent_mass`); the coupling blocks come
from the bodies off the c.v. (``[added_mass] coupling = "diagonal"`` keeps only the
diagonal of ``M_A``, the model before the coupled patch).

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
last patch in ``mjData.userdata`` (the ``M_patched`` field of
:data:`~hla_mj.simulation.kernel_layout.OUTPUT`,
per ``MjData``, so ``mujoco.rollout`` threads and a vehicle switched between kernels
keep it) and adds nothing when ``d.M`` still holds them bit for bit (a recomputed ``M``
differs from them by ``A``).

``M`` is stored as the CSR lower triangle (``m.M_rowadr``, ``M_rownnz``, ``M_colind``).
MuJoCo's *simple body* optimization would store a lone free body's block as its
diagonal only, leaving no room for the off-diagonal terms; the hull is
compiled with ``simple="false"`` (:mod:`hla_mj.vehicle.mjcf`) and
:func:`hull_block_index` checks that its block is stored whole. With the hull fixed
(``payload-only``) there is no hull degree of freedom and nothing to add to it.

A free (slung) container's own apparent mass (its box matrix about its c.g., its axes)
is patched the same way into its own free joint's block (compiled with
``simple="false"`` too), with full coupling (``ApparentMass.payload_in_step``).
"""
from __future__ import annotations

import mujoco
import numpy as np

from hla_mj.forces.added_mass import generalized_apparent_mass
from hla_mj.simulation.kernel_layout import N_PATCHED

__all__ = ["PATCHED", "hull_block_index", "hull_block_A", "generalized_A", "needs_projection"]

#: (row, column) in the hull's 6 x 6 block of the entries ``A`` fills: its whole lower
#: triangle, row by row (21 entries), since a body off the c.v. (the tail panels, the
#: rotor discs, a rigid container) couples translation and rotation.
PATCHED = tuple((i, j) for i in range(6) for j in range(i + 1))
assert len(PATCHED) == N_PATCHED


def hull_block_index(m: mujoco.MjModel, dof: int, pairs=PATCHED, missing: int | None = None) -> np.ndarray:
    """Indices in ``mjData.M`` of the :data:`PATCHED` entries (or of ``pairs``) of the block
    of the free joint at ``dof`` (the hull's, or a free container's; ``missing``, if given,
    for an entry not stored: zero by MuJoCo's simple-body storage).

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


def hull_block_A(R: np.ndarray, M_A: np.ndarray) -> np.ndarray:
    """The apparent mass at the :data:`PATCHED` entries for the hull's MuJoCo rotation
    ``R``: the lower triangle of ``J^T M_A J`` (``M_A`` 6 x 6 about the c.v., paper body
    axes), by the step's own :func:`~hla_mj.forces.added_mass.generalized_apparent_mass`."""
    out = np.empty(N_PATCHED)
    generalized_apparent_mass(np.ascontiguousarray(np.asarray(R, dtype=float).reshape(3, 3)),
                              np.ascontiguousarray(M_A, dtype=float), out)
    return out


def generalized_A(R: np.ndarray, M_A: np.ndarray) -> np.ndarray:
    """``J^T M_A J`` on the hull's free joint, the full symmetric 6 x 6 (from
    :func:`hull_block_A`)."""
    low = hull_block_A(R, M_A)
    A = np.zeros((6, 6))
    for k, (i, j) in enumerate(PATCHED):
        A[i, j] = A[j, i] = low[k]
    return A


def needs_projection(m: mujoco.MjModel) -> bool:
    """Whether ``mj_projectConstraint`` must run again after the patch: the dual solver
    (PGS) and the ``diagexact`` flag use its ``efc_AR`` / ``efc_Y`` (built from ``M``)."""
    return (m.opt.solver == mujoco.mjtSolver.mjSOL_PGS
            or bool(m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
            or m.opt.noslip_iterations > 0)
