"""Offscreen video (hla_mj.experiments.render): frames written, moving, with cables, payload and rotors."""
import numpy as np

from hla_mj import units


def _read_frames(path):
    """All frames of an mp4 as (n, H, W, 3) uint8, through imageio-ffmpeg's reader."""
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])


def test_short_video_has_the_requested_frames(tmp_path):
    """A short run with --video semantics writes an mp4 with round(duration fps / speed)
    frames (here 0.6 s at 10 frames/s: 6), of the requested size, and successive frames
    differ (the following camera, the overlay clock and the turning rotors)."""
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
