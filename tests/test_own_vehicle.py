"""Your own airship: vehicle files that extend another, derived parameters, a lone
vehicle file, ``hla-mj vehicle show`` and one trim for the CLI and Python (issue 17)."""
import json
import shutil

import numpy as np
import pytest

from hla_mj import Airship, load_vehicle, trim, units
from hla_mj.core.geometry import hull_volume, profile_exponent_for_volume, thin_shell_radii_of_gyration
from hla_mj.core.validation import ParameterError

LONG = 'extends = "bqr"\n[hull]\nlength_ft = 260\nvolume_ft3 = 1.75e6\n'


@pytest.fixture(scope="module")
def long_vehicle(tmp_path_factory):
    p = tmp_path_factory.mktemp("long") / "long.toml"
    p.write_text(LONG)
    return load_vehicle(p)


def test_partial_file_buoyancy_scales_with_volume(vehicle, long_vehicle):
    """Closed form: the gross lift (rho_air - rho_gas) g V fill scales with the volume
    (1.75e6 / 1.5e6), the gas mass too; the derived exponent's profile holds that volume."""
    v = long_vehicle
    assert v.buoyancy / vehicle.buoyancy == pytest.approx(1.75 / 1.5, rel=1e-12)
    assert v.gas_mass / vehicle.gas_mass == pytest.approx(1.75 / 1.5, rel=1e-12)
    assert v.hull_length == pytest.approx(260 * units.FT)
    assert hull_volume(v.hull_length, v.hull_diameter, v.hull_profile_exponent) == pytest.approx(
        1.75e6 * units.FT3, rel=1e-6)
    assert v.provenance["hull.length_ft"] == "given"
    assert v.provenance["hull.diameter_ft"] == "inherited"
    for k in ("hull.profile_exponent", "hull.radius_of_gyration_x_ft", "tail.ac_x_ft", "tail.ac_radius_ft",
              "lpu.x_ft"):
        assert v.provenance[k].startswith("derived"), k


def test_partial_file_stations_follow_the_hull(vehicle, long_vehicle):
    """Closed form: the tail and the LPUs keep their stations as fractions of the hull
    length, and the tail panels' roots stay on the hull surface (a.c. radius minus the
    hull radius at the station is the parent's 0.42 of the panel span)."""
    from hla_mj.core.geometry import hull_radius
    b, v = vehicle, long_vehicle
    tb, tv = b.components["tail"], v.components["tail"]
    assert (0.5 * v.hull_length - tv.ac_x) / v.hull_length == pytest.approx(
        (0.5 * b.hull_length - tb.ac_x) / b.hull_length, rel=1e-5)
    np.testing.assert_allclose(v.lpu.cg_b[:, 0] / v.hull_length, b.lpu.cg_b[:, 0] / b.hull_length, rtol=1e-5)

    def root_gap(veh, t):
        return t.ac_radius - hull_radius(0.5 * veh.hull_length - t.ac_x, veh.hull_length, veh.hull_diameter,
                                         veh.hull_profile_exponent)
    assert root_gap(v, tv) == pytest.approx(root_gap(b, tb), rel=1e-4)


def test_partial_file_trims_and_linearizes(long_vehicle):
    """Regression: the longer, bigger hull trims loaded at 44 ft/s within the limits
    and linearizes to a finite plant whose heave root is a stable real root (as the BQR's)."""
    from hla_mj import linearize
    ship = Airship(long_vehicle, "loaded")
    try:
        op = trim(ship, speed=44 * units.FT)
        assert op.converged and op.max_residual < 1e-6
        lin = linearize(op, ship, states="flight")
        A = np.asarray(lin.ss.A)
        assert np.all(np.isfinite(A))
        ev = np.linalg.eigvals(A)
        assert np.any((np.abs(ev.imag) < 1e-9) & (ev.real < -0.1))
    finally:
        ship.close()


def test_lone_vehicle_file_works(tmp_path, vehicle):
    """Regression: a copy of vehicle.toml alone in an empty folder loads, builds its MuJoCo
    model from the package's MJCF skeleton and finds the package's controller file."""
    from hla_mj.analysis.info import vehicle_info
    from hla_mj.control.controller_file import default_controller_path
    from hla_mj.vehicle.mjcf import mjcf_path, scene_path
    p = tmp_path / "vehicle.toml"
    shutil.copyfile(vehicle.path, p)
    v = load_vehicle(p)
    assert mjcf_path(v).exists() and scene_path(v).exists() and default_controller_path(v).exists()
    info = vehicle_info(v, "slung")
    ref = vehicle_info(vehicle, "slung")
    assert info["weight_lb"] == ref["weight_lb"]
    Airship(v, "slung").close()


def test_profile_exponent_solve_and_error():
    """Closed form: the BQR's L, D, V give the file's n = 2.5005 (to 1e-4); a volume beyond
    the cylinder-like n = 6 has no exponent, and the error names the field and the volumes."""
    assert profile_exponent_for_volume(240.0, 103.0, 1.5e6) == pytest.approx(2.5005, abs=1e-4)
    with pytest.raises(ValueError, match="no profile exponent"):
        profile_exponent_for_volume(240.0, 103.0, 2.0e6)


def test_underivable_exponent_is_a_parameter_error(tmp_path):
    """A hull too thin for its volume: ParameterError naming hull.profile_exponent and what to change."""
    p = tmp_path / "v.toml"
    p.write_text('extends = "bqr"\n[hull]\nlength_ft = 200\nvolume_ft3 = 1.75e6\n')
    with pytest.raises(ParameterError, match=r"hull.profile_exponent: cannot be derived.*hull.volume_ft3"):
        load_vehicle(p)


def test_thin_shell_radii_closed_forms():
    """Closed form: a thin spherical shell (n = 2, L = D) has k^2 = 2/3 R^2 about every axis."""
    kx, ky, kz = thin_shell_radii_of_gyration(2.0, 2.0, 2.0, n=20001)
    assert kx == pytest.approx(np.sqrt(2.0 / 3.0), rel=2e-3)
    assert ky == pytest.approx(np.sqrt(2.0 / 3.0), rel=2e-3)


def test_derived_keyword_station_fraction_and_chain(tmp_path, vehicle):
    """A file may ask for a value "derived" and give stations as fractions; an extends chain
    of two files resolves; a circle is refused."""
    a = tmp_path / "a.toml"
    a.write_text('extends = "bqr"\n[hull]\nprofile_exponent = "derived"\n[tail]\nac_station_fraction = 0.9\n')
    b = tmp_path / "b.toml"
    b.write_text('extends = "a.toml"\n[lpu]\nstation_fraction = [0.25, 0.25, 0.75, 0.75]\n')
    v = load_vehicle(b)
    assert v.hull_profile_exponent == pytest.approx(2.5005, abs=1e-4)
    assert v.components["tail"].ac_x == pytest.approx((0.5 - 0.9) * 240 * units.FT, rel=1e-6)
    np.testing.assert_allclose(v.lpu.cg_b[:, 0] / units.FT, [60, 60, -60, -60], rtol=1e-6)
    assert "ac_station_fraction" not in v.toml["tail"]
    assert v.provenance["tail.ac_x_ft"].startswith("inherited")
    c = tmp_path / "c.toml"
    c.write_text('extends = "d.toml"\n')
    (tmp_path / "d.toml").write_text('extends = "c.toml"\n')
    with pytest.raises(ParameterError, match="circle"):
        load_vehicle(c)
    with pytest.raises(ParameterError, match="built-in"):
        (tmp_path / "e.toml").write_text('extends = "nosuchship"\n')
        load_vehicle(tmp_path / "e.toml")


def test_overrides_rederive(vehicle):
    """Vehicle.with_overrides: a changed length re-derives the exponent and stations
    instead of tripping the volume check (the same rule as a file that extends)."""
    v = vehicle.with_overrides({"hull": {"length_ft": 260.0, "volume_ft3": 1.75e6}})
    assert v.provenance["hull.profile_exponent"].startswith("derived")
    assert v.buoyancy / vehicle.buoyancy == pytest.approx(1.75 / 1.5)
    same = vehicle.with_overrides({"tail": {"efficiency": 0.7}})
    assert same.hull_profile_exponent == vehicle.hull_profile_exponent


def test_vehicle_show_cli(tmp_path, capsys):
    """hla-mj vehicle show: every value with its status; JSON and text agree."""
    from hla_mj.cli import main
    p = tmp_path / "long.toml"
    p.write_text(LONG)
    assert main(["vehicle", "show", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["values"]
    assert out["hull.length_ft"] == {"value": 260, "status": "given"}
    assert out["hull.diameter_ft"]["status"] == "inherited"
    assert out["hull.profile_exponent"]["status"].startswith("derived")
    assert main(["vehicle", "show", str(p), "--only", "derived"]) == 0
    text = capsys.readouterr().out
    assert "hull.profile_exponent" in text and "hull.diameter_ft" not in text


def test_cli_trim_is_python_trim(capsys):
    """Regression: hla-mj trim (on the native route by default, and says so) gives the
    Python trim's operating point (payload aerodynamics on) to 1e-9; --kernel python (the
    same compiled evaluation from a Python callback) too; --paper-convention turns them
    off and the output says so."""
    from hla_mj.cli import main
    ship = Airship(config="loaded")
    try:
        ref = trim(ship, speed=44 * units.FT).summary()["power_hp"]["total"]
    finally:
        ship.close()
    assert main(["trim", "--config", "loaded", "--speed", "44", "--json"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert on["payload_aero"] is True and on["power_hp"]["total"] == pytest.approx(ref, rel=1e-9)
    assert on["kernel"] == "native"
    assert main(["trim", "--config", "loaded", "--speed", "44", "--json", "--kernel", "python"]) == 0
    nat = json.loads(capsys.readouterr().out)
    assert nat["kernel"] == "python" and nat["power_hp"]["total"] == pytest.approx(ref, rel=1e-9)
    assert main(["trim", "--config", "loaded", "--speed", "44", "--json", "--paper-convention"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert off["payload_aero"] is False and off["power_hp"]["total"] < ref


def test_experiment_flies_a_partial_vehicle_file(tmp_path):
    """An experiment's [vehicle] file may extend the built-in vehicle: it trims and flies
    (1 s) with the derived hull (regression: the run completes, the trim power is the
    Python trim's for that file)."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    (tmp_path / "long.toml").write_text(LONG)
    exp = experiment_from_dict({"experiment": {"name": "long", "duration_s": 1.0},
                                "vehicle": {"file": "long.toml", "config": "loaded"},
                                "trim": {"speed_ft_s": 44.0}}, base_dir=tmp_path)
    res = run_experiment(exp, None, progress=False)
    assert res.completed
    ship = Airship(load_vehicle(tmp_path / "long.toml"), "loaded")
    try:
        ref = trim(ship, speed=44 * units.FT).summary()["power_hp"]["total"]
    finally:
        ship.close()
    assert res.point.summary()["power_hp"]["total"] == pytest.approx(ref, rel=1e-6)


def test_volume_check_names_the_exponent(vehicle):
    """A given exponent that does not hold the volume: the error gives the one that does
    (closed form: that exponent's profile holds the volume)."""
    import re
    with pytest.raises(ParameterError, match=r"n = ([\d.]+) holds it") as e:
        vehicle.with_overrides({"hull": {"length_ft": 260.0, "profile_exponent": 2.5005}})
    n = float(re.search(r"n = ([\d.]+) holds it", str(e.value)).group(1))
    assert hull_volume(260.0, 103.0, n) == pytest.approx(1.5e6, rel=1e-4)


def test_readme_vehicle_show_block_is_what_the_code_prints(tmp_path, capsys, monkeypatch):
    """Regression against the README: every line of its 'vehicle show' block (but the
    elisions) is a line hla-mj prints for examples/vehicles/bqr_260ft.toml."""
    from pathlib import Path

    from hla_mj.cli import main
    root = Path(__file__).resolve().parent.parent
    text = (root / "README.md").read_text()
    start = text.index("$ hla-mj vehicle show bqr_260ft.toml --only derived\n")
    block = text[start:text.index("```", start)].splitlines()[1:]
    shutil.copyfile(root / "examples" / "vehicles" / "bqr_260ft.toml", tmp_path / "bqr_260ft.toml")
    monkeypatch.chdir(tmp_path)
    assert main(["vehicle", "show", "bqr_260ft.toml", "--only", "derived"]) == 0
    printed = capsys.readouterr().out.splitlines()
    lines = [ln for ln in block if ln.strip() and ln.strip() != "..."]
    assert len(lines) >= 5
    for ln in lines:
        assert ln in printed, ln


def test_info_of_a_ship_that_cannot_hover_keeps_its_figures(long_vehicle):
    """The 260-ft hull unloaded displaces more air than it weighs, by more than the rotors'
    least collective can hold down (no hover trim): info still gives its weight and
    buoyancy, the hover figures None and a note naming the saturating control, instead of
    no output at all (a regression check of the failure path)."""
    from hla_mj.analysis.info import vehicle_info
    info = vehicle_info(long_vehicle, "unloaded")
    assert info["buoyancy_lb"] > info["weight_lb"] > 0.0
    assert info["hover_power_hp"] is None and info["control_effectiveness"] is None
    assert "rotor_collective" in info["performance_note"]
    json.dumps(info, allow_nan=False)


def test_resized_hull_keeps_its_structure_with_a_warning(vehicle, long_vehicle):
    """Regression (issue 29: a partial file growing the hull made the structure lighter, 73,170
    -> 68,949 lb, silently, because the inherited hull weight held the gas): the 260-ft file
    that gives no structure weight keeps the parent's structure exactly, its gas grows with the
    volume (derived), and the kept value is flagged: status, Vehicle.file_warnings, a
    VehicleFileWarning at load and info's vehicle_file_warnings all name
    hull.structure_weight_lb and the dimensions that changed."""
    from hla_mj.analysis.info import vehicle_info
    from hla_mj.vehicle.definition import VehicleFileWarning
    assert long_vehicle.hull_mass == vehicle.hull_mass
    assert long_vehicle.gas_mass / vehicle.gas_mass == pytest.approx(1.75 / 1.5, rel=1e-12)
    st = long_vehicle.provenance["hull.structure_weight_lb"]
    assert st.startswith("inherited; kept although the hull's size changed") and "length_ft 240 -> 260" in st
    assert [w.split(":")[0] for w in long_vehicle.file_warnings] == ["hull.structure_weight_lb"]
    with pytest.warns(VehicleFileWarning, match=r"hull\.structure_weight_lb.*volume_ft3 1\.5e\+06 -> 1\.75e\+06"):
        load_vehicle(long_vehicle.path)
    info = vehicle_info(long_vehicle, "unloaded", performance=False)
    assert info["vehicle_file_warnings"] == long_vehicle.file_warnings
    assert "vehicle_file_warnings" not in vehicle_info(vehicle, "unloaded", performance=False)


def test_derived_structure_scales_with_the_envelope_area(vehicle, tmp_path):
    """Closed form: structure_weight_lb = "derived" is the parent's structure times the ratio of
    the envelope areas (same areal density), each area the ring integral of the profile, which
    gives pi D^2 for a sphere; no warning then. The shipped 260-ft example does this."""
    import math
    import warnings

    from hla_mj.core.geometry import hull_surface_area
    assert hull_surface_area(10.0, 10.0, 2.0) == pytest.approx(math.pi * 100.0, rel=1e-6)
    p = tmp_path / "long.toml"
    p.write_text(LONG + 'structure_weight_lb = "derived"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = load_vehicle(p)
    ratio = (hull_surface_area(260.0, 103.0, v.hull_profile_exponent)
             / hull_surface_area(240.0, 103.0, vehicle.hull_profile_exponent))
    w0, w1 = vehicle.toml["hull"]["structure_weight_lb"], v.toml["hull"]["structure_weight_lb"]
    assert w1 == pytest.approx(w0 * ratio, rel=1e-6) and 1.05 < ratio < 1.2
    assert v.provenance["hull.structure_weight_lb"].startswith("derived: the parent's")
    assert not v.file_warnings
    from hla_mj.experiments.examples import example_path
    assert load_vehicle(example_path("bqr_260ft", "vehicle")).toml["hull"]["structure_weight_lb"] == w1


def test_info_and_vehicle_show_use_the_same_names(capsys):
    """Regression (issue 29: info printed hull weight_lb 68949 where vehicle show printed
    hull.weight_lb 88900, one name for two quantities): every value info reports under hull and
    buoyancy is the vehicle file's value of the same dotted name in vehicle show, equal."""
    from hla_mj.cli import main
    assert main(["info", "--vehicle", "bqr_260ft", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert main(["vehicle", "show", "bqr_260ft", "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)["values"]
    n = 0
    for table in ("hull", "buoyancy"):
        for k, val in info[table].items():
            assert shown[f"{table}.{k}"]["value"] == pytest.approx(val, rel=1e-12), k
            n += 1
    assert n >= 6 and "hull.structure_weight_lb" in shown
    assert info["weight_lb"] == pytest.approx(
        info["hull"]["structure_weight_lb"] + info["hull"]["systems_weight_lb"] + info["lifting_gas_weight_lb"]
        + 4 * shown["lpu.weight_lb"]["value"], rel=1e-4)
