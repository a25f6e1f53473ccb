"""The drawn vehicle follows the vehicle file: the hull mesh from its meridian profile,
the tail panels rooted on the hull surface; video presets; tqdm progress (issue 17)."""
import numpy as np
import pytest

from hla_mj.core.geometry import hull_radius, hull_volume


def _mesh_volume(v, f):
    t = v[f]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def test_hull_mesh_holds_the_profile_volume(vehicle):
    """Closed form: the closed, outward-wound mesh's volume (divergence theorem) is the
    profile's volume (the file's 1.5e6 ft^3) within the polygon's 0.5 %; its length and
    largest radius are the hull's."""
    from hla_mj.vehicle.mjcf import hull_mesh
    v, f = hull_mesh(vehicle)
    vol = _mesh_volume(v, f)
    ref = hull_volume(vehicle.hull_length, vehicle.hull_diameter, vehicle.hull_profile_exponent)
    assert vol == pytest.approx(ref, rel=5e-3) and vol < ref      # inscribed polygons: a little less
    assert np.ptp(v[:, 0]) == pytest.approx(vehicle.hull_length)
    assert np.hypot(v[:, 1], v[:, 2]).max() == pytest.approx(0.5 * vehicle.hull_diameter, rel=1e-3)


def test_tail_panels_rooted_on_the_hull(vehicle):
    """Closed form: each panel's root vertices lie on the hull surface (radius = the
    profile's at their station, within the plate's half thickness), its tip one span out."""
    from hla_mj.forces.tail import tail_panel_geometry
    from hla_mj.vehicle.mjcf import tail_panel_mesh
    geo = tail_panel_geometry(vehicle.components["tail"])
    L, D, n = vehicle.hull_length, vehicle.hull_diameter, vehicle.hull_profile_exponent
    for i in range(2):
        v, f = tail_panel_mesh(vehicle, geo, i)
        assert _mesh_volume(v, f) > 0.0
        root = v[0::4]
        r = np.hypot(root[:, 1], root[:, 2])
        np.testing.assert_allclose(r, hull_radius(0.5 * L - root[:, 0], L, D, n), atol=0.02 * geo["chord"])


def test_model_draws_meshes(vehicle):
    """The compiled model draws the envelope and both panels as meshes (MuJoCo's fluid
    model stays off: the meshes are visual only)."""
    import mujoco
    from hla_mj.vehicle.mjcf import build_model
    m = build_model(vehicle, "slung")
    for g in ("envelope", "tail_right_panel", "tail_left_panel"):
        assert m.geom(g).type[0] == mujoco.mjtGeom.mjGEOM_MESH
    assert m.opt.density == 0.0


def test_video_presets():
    """The default (quick) preset and hd; a [video] table's keys override the preset."""
    from hla_mj.core.validation import ParameterError
    from hla_mj.experiments.render import VideoSpec
    q, hd = VideoSpec(), VideoSpec.from_table({"preset": "hd"})
    assert (q.width, q.height, q.fps) == (640, 360, 15.0)
    assert (hd.width, hd.height, hd.fps) == (1280, 720, 30.0)
    assert VideoSpec.from_table({"preset": "hd", "fps": 10.0}).fps == 10.0
    with pytest.raises(ParameterError, match="video.preset"):
        VideoSpec.from_table({"preset": "4k"})


def test_progress_bar_has_eta(capsys):
    """The tqdm bars show the count and the remaining time when enabled, nothing when not."""
    from hla_mj.core.progress import progress
    assert list(progress(range(3), "demo", True)) == [0, 1, 2]
    err = capsys.readouterr().err
    assert "demo" in err and "3/3" in err and "<" in err
    assert list(progress(range(3), "quiet", False)) == [0, 1, 2]
    assert "quiet" not in capsys.readouterr().err
