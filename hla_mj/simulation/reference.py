"""The reference force path of :class:`~hla_mj.simulation.airship.Airship`: the
Python control callback that feeds the numpy force models of :mod:`hla_mj.forces`
(the readable statement of the physics the compiled kernel is tested against), the
cables, buoyancy, and the hull's apparent mass put into MuJoCo's own mass matrix
(:mod:`~hla_mj.simulation.apparent_mass`)."""
from __future__ import annotations

import mujoco
import numpy as np

from hla_mj.core.mathutil import cross3, skew
from hla_mj.forces.added_mass import kirchhoff_velocity_terms
from hla_mj.forces.cable import cable_tension
from hla_mj.forces.hull import hull_forces
from hla_mj.forces.mixer import mix
from hla_mj.forces.parasite import flat_plate_drag
from hla_mj.forces.payload import payload_forces
from hla_mj.forces.propeller import propeller_forces
from hla_mj.forces.rotor import rotor_forces
from hla_mj.forces.tail import tail_forces
from hla_mj.simulation.apparent_mass import hull_block_A
from hla_mj.simulation.kernel_layout import U_M_PATCHED
from hla_mj.simulation.points import _FLIP, P_PAYLOAD, P_PROP, P_ROTOR, P_TAIL

__all__ = ["ReferenceCallback"]


class ReferenceCallback:
    """Mixin of :class:`~hla_mj.simulation.airship.Airship`: its reference ``mjcb_control``."""

    # ------------------------------------------------------------------ the hot path
    def _callback(self, m, d) -> None:
        qf = self._qf
        qf[:] = 0.0
        en = self.enable
        loads = self.loads
        ctrl = d.ctrl
        rho = self._rho
        if self.hull_free:
            a = self.hull_dof
            R = d.xmat[self.hull_id].reshape(3, 3)
            v_o = d.qvel[a:a + 3]
            w_flu = d.qvel[a + 3:a + 6]
        else:
            R = self._R_fixed
            v_o = np.zeros(3)
            w_flu = np.zeros(3)
        # 1. velocity of every point relative to the air, hull FLU axes
        V = (v_o @ R) + self._r_vel_flu @ skew(w_flu).T
        if self._wind_eval is not None:
            p_w = d.xpos[self.hull_id] + self._r_flu @ R.T
            V -= (self._wind_eval(d.time, p_w * _FLIP) * _FLIP) @ R
        Vf = V * _FLIP                                        # paper body axes
        Vf[0:1] -= ctrl[22:25]
        Vf[P_ROTOR] -= ctrl[22:25]
        Vf[P_PROP] -= ctrl[22:25]
        Vf[P_TAIL] -= ctrl[25:28]
        wf = w_flu * _FLIP
        loads.v_rel_b[:] = Vf
        F = loads.force_b
        Mo = loads.moment_b
        F[:] = 0.0
        Mo[:] = 0.0

        # 2. force models, paper axes
        if en["aero"]:
            F[0], Mo[0] = hull_forces(self._hull_p, Vf[0], wf, rho)
            F[P_TAIL], Mo[P_TAIL] = tail_forces(self._tail_p, Vf[P_TAIL], rho)
            F[P_PROP] += flat_plate_drag(self._drag_area, Vf[P_PROP], rho)
            if self.rigid_payload and self.payload_aero:
                vp = Vf[P_PAYLOAD] @ self._Rp_rel                    # hull -> payload axes
                fp, mp = payload_forces(self._payload_p, vp, wf @ self._Rp_rel, rho)
                F[P_PAYLOAD] += self._Rp_rel @ fp
                Mo[P_PAYLOAD] += self._Rp_rel @ mp
        controls, clipped = mix(self.mixer, ctrl[0:6], ctrl[6:22], out=loads.controls)
        loads.clipped[:] = clipped
        if en["rotors"]:
            rot = rotor_forces(self._rotor_p, Vf[P_ROTOR], wf, controls[0::4],
                               controls[1::4], controls[2::4], self._rdir, rho)
            prop = propeller_forces(self._prop_p, Vf[P_PROP], wf,
                                    controls[3::4], self._pdir, rho)
            F[P_ROTOR] += rot.force_b
            Mo[P_ROTOR] += rot.moment_b
            F[P_PROP] += prop.force_b
            Mo[P_PROP] += prop.moment_b
            loads.rotor, loads.propeller = rot, prop
        if en["added_mass"] and self.hull_free:
            # Kirchhoff velocity terms, and the frame term M11 (omega x v_r) that
            # appears because MuJoCo's qacc is the inertial (not body-axis)
            # acceleration of the origin.
            fk, mk = kirchhoff_velocity_terms(self._am, Vf[0], wf)
            F[0] += fk + self._am[:3] * cross3(wf, Vf[0])
            Mo[0] += mk

        # 3. sum about the hull origin (the c.v.), MuJoCo axes
        F_flu = F * _FLIP
        M_flu = Mo * _FLIP
        F_tot = F_flu.sum(0)
        M_tot = (cross3(self._r_flu, F_flu) + M_flu).sum(0)
        if self.hull_free:
            qf[a:a + 3] = R @ F_tot
            qf[a + 3:a + 6] = M_tot
            if en["buoyancy"]:
                qf[a + 2] += self._buoy
        loads.buoyancy = self._buoy if en["buoyancy"] else 0.0   # displaced-air weight, N

        if self.payload_free:
            self._payload_and_cables(m, d, qf)

        # 4. added mass: M + A in MuJoCo's own mass matrix (its smooth acceleration and
        #    its constraint solver, the mast's coupling and the ground's contacts, all
        #    see it); qfrc_passive carries the true forces only
        if en["added_mass"] and self.hull_free:
            self._patch_mass_matrix(m, d, R)
        d.qfrc_passive[:] = qf

    def _payload_and_cables(self, m, d, qf: np.ndarray) -> None:
        b = self.payload_dof
        Rp = d.xmat[self.payload_id].reshape(3, 3)
        if self.enable["aero"] and self.payload_aero:
            vp = d.qvel[b:b + 3] @ Rp
            if self._pay_wind_eval is not None:
                vp = vp - (self._pay_wind_eval(d.time, d.xpos[self.payload_id][None, :] * _FLIP)[0] * _FLIP) @ Rp
            fp, mp = payload_forces(self._payload_p, vp * _FLIP,
                                    d.qvel[b + 3:b + 6] * _FLIP, self._rho)
            self.loads.payload_force_b, self.loads.payload_moment_b = fp, mp
            qf[b:b + 3] += Rp @ (fp * _FLIP)
            qf[b + 3:b + 6] += mp * _FLIP
        if self.enable["buoyancy"]:
            qf[b + 2] += self._payload_buoy
        ids = self.cable_ids
        sl = self.vehicle.payload.sling
        T = cable_tension(d.ten_length[ids], d.ten_velocity[ids], sl.rest_length, sl.stiffness, sl.damping)
        if not self._sling_attached:
            T = np.zeros_like(T)       # released: every cable carries exactly nothing
        self.loads.cable_tension = T
        J = d.ten_J.reshape(m.ntendon, m.nv)[ids]
        # Cable by cable, as the kernel sums them. Not T @ J: BLAS's summation order
        # leaves the mirror pairs' rounding (1e-12 N of 1e5) as a side force in
        # symmetric flight, which the unstable sway-yaw root grows (to 3e-4 of the side
        # velocity in 60 s: benchmarks/kernel_trajectories.py).
        for c in range(len(ids)):
            qf -= T[c] * J[c]

    def _patch_mass_matrix(self, m, d, R: np.ndarray) -> None:
        """Add the hull's apparent mass to ``d.M`` and re-factorize (once per position stage).

        ``d.M``'s hull block equal to the last patched one (kept in ``d.userdata``) means
        the position stage was skipped since (``mj_forwardSkip``, ``mjd_transitionFD``'s
        velocity and control columns): it already holds ``M + A``."""
        idx = self._M_idx
        done = d.userdata[U_M_PATCHED:U_M_PATCHED + 9]
        if np.array_equal(d.M[idx], done):
            return
        d.M[idx] += hull_block_A(R, self._am)
        mujoco.mj_factorM(m, d)
        if self._M_project:
            mujoco.mj_projectConstraint(m, d)
        done[:] = d.M[idx]

    def _update_A(self, R: np.ndarray) -> np.ndarray:
        """The hull's apparent mass in generalized coordinates, (nv, nv)."""
        a = self.hull_dof
        A = self._A
        A[a:a + 3, a:a + 3] = (R * self._am[:3]) @ R.T   # R M11 R^T; the rotational block is constant
        return A
