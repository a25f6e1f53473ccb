"""Offscreen video (hla_mj.experiments.render): frames written, moving, with cables, payload and rotors."""
import numpy as np
import pytest

from hla_mj import units


def _read_frames(path):
    """All frames of an mp4 as (n, H, W, 3) uint8, through ``mediapy.read_video`` (the
    bundled ffmpeg, as a user reads the file)."""
    import mediapy

    from hla_mj.experiments.render import set_mediapy_ffmpeg
    set_mediapy_ffmpeg()
    return np.asarray(mediapy.read_video(str(path)))


def test_short_video_has_the_requested_frames(tmp_path):
    """A short run with --video semantics writes an mp4 with round(duration fps / speed)
    frames (here 0.6 s at 10 frames/s: 6), of the requested size, and successive frames
    differ (the following camera, the overlay clock and the turning rotors). The file
    reads back with ``mediapy.read_video`` (ffmpeg 9 refused mediapy's ``-vsync``)."""
    from hla_mj.experiments.experiment import Experiment, Signal
    from hla_mj.experiments.runner import run_experiment
    from hla_mj.experiments.render import VideoSpec
    spec = VideoSpec(width=192, height=108, fps=10.0, antialias=0)
    exp = Experiment(config="slung", trim={"speed": 44.0 * units.FT}, duration=0.6, video=spec,
                     inputs=[Signal("step", "pitch", 2.0 * units.DEG, start=0.0)])
    res = run_experiment(exp, tmp_path)
    assert res.summary["video"]["frames"] == 6
    frames = _read_frames(tmp_path / "video.mp4")
    assert frames.shape == (6, 108, 192, 3)
    diffs = [np.abs(frames[i + 1].astype(int) - frames[i].astype(int)).sum() for i in range(5)]
    assert min(diffs) > 0


def test_scene_shows_cables_payload_and_turning_rotors(vehicle):
    """The rendered scene of the slung configuration shows the payload container and the
    cables (segmentation: pixels of the container geom and of tendons), and the rotor
    blades are drawn at the rotor angle Omega t (their scene orientation turns between
    two times while the physics state is the same)."""
    import mujoco
    from hla_mj import Airship
    from hla_mj.experiments.render import SceneRenderer, VideoSpec
    ship = Airship(vehicle, "slung")
    try:
        sr = SceneRenderer(ship.model, vehicle, VideoSpec(width=320, height=180, antialias=0,
                                                          distance=250.0 * units.FT))
        try:
            seg = sr.image(ship.data.qpos.copy(), 0.0, segmentation=True)
            objid, objtype = seg[..., 0], seg[..., 1]
            container = ship.model.geom("container").id
            assert np.sum((objtype == mujoco.mjtObj.mjOBJ_GEOM) & (objid == container)) > 0
            assert np.sum(objtype == mujoco.mjtObj.mjOBJ_TENDON) > 0
            blade = ship.model.geom("lpu1_rotor_blade").id

            def blade_mat(t):
                sr.image(ship.data.qpos.copy(), t)
                sc = sr.renderer.scene
                g = next(sc.geoms[i] for i in range(sc.ngeom)
                         if sc.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM and sc.geoms[i].objid == blade)
                return np.array(g.mat, dtype=float).reshape(3, 3)
            a, b = blade_mat(0.0), blade_mat(0.05)
            ang = np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1)))
            assert ang > 1.0
        finally:
            sr.close()
    finally:
        ship.close()


def _mask(seg, objtype, objid):
    return (seg[..., 1] == objtype) & (seg[..., 0] == objid)


def _frames_of_path(sr, qpos, spec):
    """Segmentation images (n, H, W, 2) of positions ``qpos`` through the camera path."""
    from hla_mj.experiments.render import camera_path
    p = camera_path(sr.model, qpos, spec)
    return [sr.image(qpos[j], 0.1 * j, segmentation=True,
                     view=(p.lookat[j], p.distance[j], p.azimuth[j], p.elevation[j], p.fovy[j]))
            for j in range(qpos.shape[0])]


def _flight_path(ship, n=8, dt=1.0):
    """Positions of the ship flying 13.4 m/s (44 ft/s) north and starting a 2 m/s climb
    after 2 s: the hull (and payload) translated rigidly (a kinematic path, no physics)."""
    q0 = ship.data.qpos.copy()
    t = np.arange(n) * dt
    q = np.tile(q0, (n, 1))
    dz = 2.0 * np.maximum(t - 2.0, 0.0)
    for adr in (ship.model.jnt_qposadr[j] for j in range(ship.model.njnt)
                if ship.model.jnt_type[j] == 0):              # free joints: hull, payload
        q[:, adr] += 13.4 * t
        q[:, adr + 2] += dz
    return q


@pytest.mark.parametrize("camera", ["auto", "trail", "ground", "orbit"])
def test_camera_shows_the_vehicle_move(vehicle, camera):
    """Successive frames differ where the vehicle moves: on a path that flies and then
    climbs, the hull's pixels (segmentation) change between every pair of successive
    frames by at least 1 % of the hull's area (5 % somewhere), for the default camera and each mode
    (the chase camera fixed to the ship, the default until now, changes them by less
    than 0.5 %: the ship stands still on screen)."""
    import mujoco

    from hla_mj import Airship
    from hla_mj.experiments.render import SceneRenderer, VideoSpec
    ship = Airship(vehicle, "unloaded")
    try:
        spec = VideoSpec(width=160, height=90, fps=1.0, camera=camera).resolved("flight", 100.0)
        sr = SceneRenderer(ship.model, vehicle, spec)
        try:
            q = _flight_path(ship)
            hull = ship.model.geom("envelope").id
            masks = [_mask(s, mujoco.mjtObj.mjOBJ_GEOM, hull) for s in _frames_of_path(sr, q, spec)]
            chase = [_mask(s, mujoco.mjtObj.mjOBJ_GEOM, hull)
                     for s in _frames_of_path(sr, q, VideoSpec(width=160, height=90, fps=1.0,
                                                               camera="chase").resolved())]
        finally:
            sr.close()
    finally:
        ship.close()
    assert all(m.sum() > 30 for m in masks)                      # the hull is in every frame

    def change(ms):
        return [np.sum(a ^ b) / max(a.sum(), 1) for a, b in zip(ms[:-1], ms[1:])]
    assert min(change(masks)) > 0.01 and max(change(masks)) > 0.05, change(masks)
    assert max(change(chase)) < 0.005, change(chase)


def test_payload_operations_frame_container_cables_and_ground(vehicle):
    """In a payload operation the default camera (ground, on the container) has, at
    lift-off the container over 250 px at 320 x 180 (1000 px at 640 x 360; it was 189 px
    there, 14 px tall, in the whole-ship chase view), the cables and the ground in frame;
    and the container moves up the screen as it lifts off (the camera pans after it
    with a lag)."""
    import mujoco

    from hla_mj import Airship
    from hla_mj.experiments.experiment import Experiment
    from hla_mj.experiments.render import SceneRenderer, VideoSpec, video_kind
    # the LPUs where the frame was measured (before issue 26's session-8 refit moved them
    # 1.4 ft fore-aft and 0.9 ft outboard: one container pixel fewer at lift-off, the rise
    # 3.01 -> 3.00 px); this test checks the camera, not the calibration
    vehicle = vehicle.with_overrides({"lpu": {"x_ft": [56.6, 56.6, -56.6, -56.6],
                                              "y_ft": [94.1, -94.1, -94.1, 94.1],
                                              "z_ft": [39.5, 39.5, 39.5, 39.5]}})
    exp = Experiment(config="slung", trim={"payload_on_ground": True}, ground_contact=True)
    assert video_kind(exp) == "payload_ops"
    spec = VideoSpec(width=320, height=180, fps=1.0).resolved(video_kind(exp))
    assert (spec.camera, spec.target) == ("ground", "payload")
    ship = Airship(vehicle, "slung")
    try:
        m = ship.model
        q0 = ship.data.qpos.copy()
        pay = m.body("payload").id
        mujoco.mj_kinematics(m, ship.data)
        drop = ship.data.xpos[pay][2] - 0.5 * m.geom_size[m.geom("container").id][2] * 2.0
        q = np.tile(q0, (5, 1))
        for j in range(m.njnt):
            if m.jnt_type[j] == 0:
                q[:, m.jnt_qposadr[j] + 2] -= drop                      # container on the ground
        rise = np.array([0.0, 0.0, 0.5, 1.5, 3.0])                      # lift-off after 1 s
        for j in range(m.njnt):
            if m.jnt_type[j] == 0:
                q[:, m.jnt_qposadr[j] + 2] += rise
        sr = SceneRenderer(m, vehicle, spec)
        try:
            segs = _frames_of_path(sr, q, spec)
        finally:
            sr.close()
        cont = [_mask(s, mujoco.mjtObj.mjOBJ_GEOM, m.geom("container").id) for s in segs]
        ground = _mask(segs[0], mujoco.mjtObj.mjOBJ_GEOM, m.geom("ground").id)
        cables = segs[0][..., 1] == mujoco.mjtObj.mjOBJ_TENDON
    finally:
        ship.close()
    assert cont[0].sum() > 250, cont[0].sum()
    assert ground.sum() > 0.1 * ground.size and cables.sum() > 15
    rows = [np.mean(np.nonzero(c)[0]) for c in cont]
    assert rows[0] - rows[-1] > 3.0, rows                               # up the screen


def test_both_tail_panels_lit(vehicle):
    """Both vee-tail panels are lit from behind either quarter: the darker panel's
    mean red level is at least 60 % of the brighter's (it was 26 %: the sun does not
    see the outer, downward face, and only ambient light reached it)."""
    import mujoco

    from hla_mj import Airship
    from hla_mj.experiments.render import SceneRenderer, VideoSpec
    ship = Airship(vehicle, "unloaded")
    try:
        q = ship.data.qpos.copy()
        for az in (30.0, -30.0):
            sr = SceneRenderer(ship.model, vehicle, VideoSpec(width=320, height=180, camera="chase",
                                                              azimuth_deg=az))
            try:
                img, seg = sr.image(q, 0.0).astype(float), sr.image(q, 0.0, segmentation=True)
            finally:
                sr.close()
            red = [img[_mask(seg, mujoco.mjtObj.mjOBJ_GEOM, ship.model.geom(f"tail_{s}_panel").id)][:, 0].mean()
                   for s in ("right", "left")]
            assert min(red) > 0.6 * max(red), (az, red)
    finally:
        ship.close()


def test_video_camera_options_checked():
    """A [video] table's camera and target are checked against the modes, naming the field."""
    from hla_mj.core.validation import ParameterError
    from hla_mj.experiments.render import VideoSpec
    assert VideoSpec.from_table({"camera": "orbit", "orbit_deg_s": 3.0}).camera == "orbit"
    with pytest.raises(ParameterError, match="video.camera"):
        VideoSpec.from_table({"camera": "helicopter"})
    with pytest.raises(ParameterError, match="video.target"):
        VideoSpec.from_table({"target": "mast"})
