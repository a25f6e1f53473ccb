"""Payload operations on :class:`~hla_mj.simulation.airship.Airship`: the sling let go
and hooked up, the container on the ground (its contact force, height, resting pose
under the hook), the hook's load and offset."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from hla_mj.core import units
from hla_mj.forces.cable import cable_tension
from hla_mj.simulation.points import _FLIP

__all__ = ["SlingAndGround"]


class SlingAndGround:
    """Mixin of :class:`~hla_mj.simulation.airship.Airship`: the sling and the ground."""

    # the sling: release and hook-up ----------------------------------------
    @property
    def sling_attached(self) -> bool:
        """The slung payload hangs on its cables (False after :meth:`release_sling`)."""
        return bool(self._sling_attached)

    def release_sling(self) -> None:
        """The sling lets go: every cable tension is exactly zero from now on.

        Takes effect at the next force evaluation (the current step's
        accelerations are recomputed by :meth:`forward`).
        """
        if not self.payload_free:
            raise ValueError(f"release: the {self.config!r} configuration has no slung payload")
        self._sling_attached = False
        mujoco.mj_forward(self.model, self.data)

    def hookup_sling(self, max_tension: float | None = None) -> None:
        """The sling attaches (the cables act again from now on).

        Parameters
        ----------
        max_tension : float, optional
            Break load of a cable, N: a hook-up whose cables would start
            stretched beyond it is refused (:class:`ValueError` naming the
            cable and its tension).
        """
        if not self.payload_free:
            raise ValueError(f"hookup: the {self.config!r} configuration has no slung payload")
        d = self.data
        ids = self.cable_ids
        sl = self.vehicle.payload.sling
        T = cable_tension(d.ten_length[ids], d.ten_velocity[ids], sl.rest_length, sl.stiffness, sl.damping)
        if max_tension is not None and np.max(T) > max_tension:
            i = int(np.argmax(T))
            raise ValueError(f"hookup: cable {sl.names[i]} would start stretched to {T[i] / units.LBF:.0f} lb, "
                             f"beyond its break load {max_tension / units.LBF:.0f} lb")
        self._sling_attached = True
        mujoco.mj_forward(self.model, self.data)

    # the ground -----------------------------------------------------------------
    def payload_ground_force(self) -> float:
        """Normal force of the ground on the container, N (0 without contact)."""
        if not self.ground_contact or self.container_geom < 0:
            return 0.0
        m, d = self.model, self.data
        total = 0.0
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if {int(c.geom1), int(c.geom2)} == {self.ground_geom, self.container_geom}:
                mujoco.mj_contactForce(m, d, i, f6)
                total += f6[0]
        return float(total)

    def payload_height(self) -> float:
        """Height of the container's lowest corner above the ground plane, m."""
        if not self.has_payload_body:
            return float("nan")
        d = self.data
        R = d.xmat[self.payload_id].reshape(3, 3)
        h = self.vehicle.payload.size * 0.5
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        return float(np.min(d.xpos[self.payload_id][2] + corners @ R[2]))

    def ground_pose(self, slack: float) -> tuple[float, np.ndarray, np.ndarray]:
        """Hull height and container position for a container on the ground under the hook.

        The container sits level on the ground plane (its bottom at z = 0),
        its c.g. under the hull's sling attachment point, with the hull at
        the height where the tightest cable is ``slack`` shorter than its
        rest length (every cable slack). The hull keeps its current attitude.

        Returns
        -------
        altitude : float
            Hull c.v. height above the ground, m.
        payload_pos_w : ndarray (3,)
            Container c.g., world, m.
        payload_quat : ndarray (4,)
            Container orientation (MuJoCo quaternion): level, the hull's heading.
        """
        d = self.data
        R = d.xmat[self.hull_id].reshape(3, 3)
        sl = self.vehicle.payload.sling
        hook = np.mean(sl.hull_points_b, axis=0) * _FLIP
        x_o = d.xpos[self.hull_id].copy()
        p_c = x_o + R @ hook
        p_c[2] = 0.5 * float(self.vehicle.payload.size[2])
        yaw = math.atan2(R[1, 0], R[0, 0])
        Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0, 0, 1.0]])
        quat = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
        apex = (R @ (np.asarray(sl.hull_points_b) * _FLIP).T).T            # world, from the c.v.
        corner = p_c + (Rz @ (np.asarray(sl.payload_points_p) * _FLIP).T).T  # level container
        dh = np.hypot(x_o[0] + apex[:, 0] - corner[:, 0], x_o[1] + apex[:, 1] - corner[:, 1])
        L = np.asarray(sl.rest_length) - slack
        if np.any(L <= dh):
            raise ValueError(f"slack: {slack / units.FT:.1f} ft leaves a cable shorter than its horizontal "
                             "span; give a smaller slack")
        z = corner[:, 2] - apex[:, 2] + np.sqrt(L * L - dh * dh)
        return float(np.min(z)), p_c, quat

    def set_payload_pose(self, pos_w: np.ndarray, quat: np.ndarray = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Put the container at rest at a world position and orientation (MuJoCo quaternion)."""
        m, d = self.model, self.data
        pa = m.jnt_qposadr[m.body_jntadr[self.payload_id]]
        b = self.payload_dof
        d.qpos[pa:pa + 3] = pos_w
        d.qpos[pa + 3:pa + 7] = quat
        d.qvel[b:b + 6] = 0.0

    def settle_payload(self, duration: float = 2.0) -> None:
        """Let the container settle into its ground contact with the hull held still.

        Steps the model for ``duration`` s, restoring the hull's state every
        step, then zeroes the container's velocity: the container ends at
        rest in its equilibrium penetration (MuJoCo's soft contact).
        """
        m, d = self.model, self.data
        qa = m.jnt_qposadr[m.body_jntadr[self.hull_id]]
        a = self.hull_dof
        q_h, v_h, t0 = d.qpos[qa:qa + 7].copy(), d.qvel[a:a + 6].copy(), d.time
        b = self.payload_dof
        for _ in range(max(1, int(round(duration / m.opt.timestep)))):
            mujoco.mj_step(m, d)
            d.qpos[qa:qa + 7], d.qvel[a:a + 6] = q_h, v_h
            d.qvel[b + 3:b + 6] *= 0.9        # settle the rocking faster; only while settling
        d.qvel[b:b + 6] = 0.0
        d.time = t0
        mujoco.mj_forward(m, d)

    def hook_load(self) -> float:
        """Downward vertical pull of the sling on the hull, N (world vertical; 0 when released).

        From the last force evaluation's cable tensions through the tendon
        Jacobian (the hull's vertical degree of freedom): a hook load cell.
        """
        T = self.loads.cable_tension
        if not self.payload_free or T is None or not self._sling_attached:
            return 0.0
        m, d = self.model, self.data
        J = d.ten_J.reshape(m.ntendon, m.nv)[self.cable_ids]
        return float(np.asarray(T) @ J[:, self.hull_dof + 2])

    def hook_point_w(self) -> np.ndarray:
        """The hull's sling attachment point (mean of its cable points), world, m."""
        d = self.data
        R = d.xmat[self.hull_id].reshape(3, 3)
        r = np.mean(self.vehicle.payload.sling.hull_points_b, axis=0) * _FLIP
        return d.xpos[self.hull_id] + R @ r

    def hook_offset(self) -> float:
        """Horizontal distance of the hull's sling attachment point from the container c.g., m."""
        if not self.has_payload_body:
            return float("nan")
        dx = self.hook_point_w() - self.data.xpos[self.payload_id]
        return float(math.hypot(dx[0], dx[1]))

