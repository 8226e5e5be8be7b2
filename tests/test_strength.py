"""Granular strength from triaxial tests (simulate/triaxial.py, porous_eos/strength.py): the
probe and the shear phase against exact answers on a solid cube (its G and K; yield at σy under
confinement), the envelope and G(ρ) tables from tests, their HDF5 round trip, and every
exporter writing the measured values instead of the assumed ones."""

import dataclasses
from pathlib import Path

import h5py
import numpy as np
import pytest

from porous_eos.branches import TriaxialTest
from porous_eos.config import load_config
from porous_eos.eos_tables import EosTables
from porous_eos.exporters import export
from porous_eos.exporters.openradioss import FN_G, FN_Y
from porous_eos.exporters._strength import granular_strength
from porous_eos.fem.material import Material
from porous_eos.fem.solver import FemSolver, StopWhen
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing.box import box_tet_mesh
from porous_eos.simulate.triaxial import PROBE_HOLD_TOLERANCE, elastic_probe, shear
from porous_eos.simulate.unloading.equilibrium import DampedHold
from porous_eos.strength import StrengthTable, fit_strength, friction_angle_deg
from porous_eos.table import read_tables

from test_openradioss import function, read_deck

CFG = load_config()
QUARTZ = Material.from_config(CFG.material)
ELASTIC_QUARTZ = dataclasses.replace(QUARTZ, yield_stress=1e15)
L = 1e-3
STORED = Path(__file__).parent / "data" / "standard_tables.h5"


def prestressed_cube(material, squeeze=3e-3):
    """A cube squeezed isotropically by ``squeeze`` (elastic), then held under local damping
    until at rest: (solver, settle, crossing)."""
    mesh = box_tet_mesh(4, L, jitter=0.2, seed=1)
    crossing = L / ELASTIC_QUARTZ.wave_speed
    speed = 2 * squeeze * L / (4 * crossing)
    prog = WallProgramme(np.array([0.0, 2 * crossing, 4 * crossing]),
                         np.array([[0.0] * 6, [0, -speed] * 3, [0.0] * 6]))
    solver = FemSolver(mesh, material, prog, dataclasses.replace(CFG.fem, output_steps=50),
                       damping=0.7)
    solver.run(StopWhen(end_time=40 * crossing))
    settle = DampedHold(CFG.simulation.unloading, CFG.fem)
    settle.damping = 0.7
    return solver, settle, crossing


def test_the_elastic_probe_of_a_solid_cube_gives_its_shear_and_bulk_moduli():
    solver, settle, crossing = prestressed_cube(ELASTIC_QUARTZ)
    probe, settled = elastic_probe(solver, settle, crossing, 0.05, CFG.simulation.unloading,
                                   ELASTIC_QUARTZ)
    assert settled
    assert probe["G"] == pytest.approx(ELASTIC_QUARTZ.shear_modulus, rel=0.01)
    assert probe["K"] == pytest.approx(ELASTIC_QUARTZ.bulk_modulus, rel=0.01)
    assert probe["M"] == pytest.approx(ELASTIC_QUARTZ.constrained_modulus, rel=0.01)
    # an isotropic body, elastic and at rest: the three axes agree and each cycle closes
    assert probe["anisotropy"] < 1e-3
    # each hold ends once the stress changes by < PROBE_HOLD_TOLERANCE of the drop per half
    # crossing, so the states a cycle compares are at rest to about that: the closures measured
    # are 0.6-1.3e-3 (they move by that much with the last bits of the arithmetic, and stay so
    # with a 10x tighter hold), well inside it; a hysteresis would leave a few percent
    assert probe["closure"] < 0.25 * PROBE_HOLD_TOLERANCE
    assert probe["G_error"] < 0.01 * probe["G"]


def test_a_confined_solid_cube_sheared_fails_at_its_yield_stress():
    """Perfect J2 plasticity: under any confinement the deviator q = σ1 − σ3 of a triaxial
    compression levels off at σy; the servo keeps the lateral stresses at σ3."""
    plastic = dataclasses.replace(QUARTZ, yield_stress=200e6, hardening=0.0)
    solver, _, _ = prestressed_cube(plastic)
    confinement = float(np.mean(solver.axis_stress()[:2]))
    assert confinement > 300e6                       # ~ K * 0.009, well above σy
    strength = dataclasses.replace(CFG.simulation.strength, max_axial_strain=0.02)
    path, failure, peaked, servo_error = shear(solver, confinement,
                                               plastic.constrained_modulus, strength)
    q = path["stress"][:, 2] - 0.5 * (path["stress"][:, 0] + path["stress"][:, 1])
    assert not peaked                                # perfect plasticity: a plateau
    assert path["axial_strain"][-1] >= 0.02
    # the failure state is the largest q: at the yield kink, just past σy
    assert q[failure] == pytest.approx(200e6, rel=0.01)
    late = path["axial_strain"] > 0.01
    assert np.all(np.abs(q[late] / 200e6 - 1.0) < 0.005)
    # the servo: off by a few % where the flow turns plastic (the lateral walls must speed up
    # from the elastic expansion to half the axial rate), on σ3 once the flow is steady
    assert servo_error < 0.1
    assert np.all(np.abs(path["stress"][late, :2] / confinement - 1.0) < 0.005)
    assert solver.state.eps_p.max() > 0.005
    assert solver.energies()["balance_error"] < 0.01


def test_the_friction_angle_of_a_cohesionless_envelope():
    # q = M p with M = 6 sin φ / (3 − sin φ): 1.2 at 30 degrees, 3 at 90
    p = np.array([1e6, 5e6, 2e7])
    assert friction_angle_deg(p, 1.2 * p) == pytest.approx(30.0, abs=1e-9)
    m = 6 * np.sin(np.radians(40)) / (3 - np.sin(np.radians(40)))
    assert friction_angle_deg(p, m * p) == pytest.approx(40.0, abs=1e-9)
    assert friction_angle_deg(p, 0.0 * p) == 0.0


def synthetic_test(density, p_f, q_f, m, lam, peaked=False, g_error=None):
    """A TriaxialTest whose path ends at the failure state (p_f, q_f) under σ3 = p_f − q_f/3."""
    s3 = p_f - q_f / 3.0
    stress = np.array([[s3, s3, s3], [s3, s3, s3 + q_f]])
    g = 0.5 * (m - lam)
    return TriaxialTest(
        rho_max=density, density=density, settled_stress=np.full(3, s3), confinement=s3,
        probe={"M": m, "lam": lam, "G": g,
               "G_error": 0.01 * abs(g) if g_error is None else g_error, "K": (m + 2 * lam) / 3,
               "anisotropy": 0.05, "closure": 0.1, "axial_strain": -1e-4},
        path={"time": np.array([0.0, 1e-5]), "axial_strain": np.array([0.0, 0.15]),
              "lateral_strain": np.zeros((2, 2)), "stress": stress,
              "density": np.array([density, density + 50])},
        failure=1, peaked=peaked, attrs={"servo_error_max": 0.01})


def stored_tables_with(tests):
    tables = read_tables(STORED)
    return dataclasses.replace(tables, strength=fit_strength(tests, tables, 0.15))


TESTS = [synthetic_test(1800.0, 8e6, 4e6, 3e9, 4e9),          # λ > M: no valid G
         synthetic_test(1900.0, 15e6, 12e6, 5e9, 4e9, g_error=0.8e9),   # G 0.5 ± 0.8 GPa
         synthetic_test(2000.0, 30e6, 33e6, 8e9, 3e9),
         synthetic_test(2200.0, 80e6, 78e6, 15e9, 5e9),
         synthetic_test(2500.0, 300e6, 270e6, 40e9, 14e9)]


def test_the_strength_tables_from_triaxial_tests():
    tables = read_tables(STORED)
    table = fit_strength(TESTS[::-1], tables, 0.15)
    # the envelope: from (0, 0) through the failure states, never decreasing
    np.testing.assert_allclose(table.pressure, [0.0, 8e6, 15e6, 30e6, 80e6, 300e6])
    np.testing.assert_allclose(table.yield_stress, [0.0, 4e6, 12e6, 33e6, 78e6, 270e6])
    assert table.yield_at(1e9) == 270e6                 # constant beyond the last test
    p = np.array([8e6, 15e6, 30e6, 80e6, 300e6])
    q = np.array([4e6, 12e6, 33e6, 78e6, 270e6])
    assert table.friction_angle_deg == pytest.approx(friction_angle_deg(p, q))
    np.testing.assert_allclose(table.test_friction_angle,
                               [friction_angle_deg([a], [b]) for a, b in zip(p, q)])
    # G(ρ) leaves out the probe that is no isotropic elasticity (λ > M, G < 0) and the one
    # whose G is below its standard error
    np.testing.assert_allclose(table.shear_density, [2000.0, 2200.0, 2500.0])
    np.testing.assert_allclose(table.shear_modulus, [2.5e9, 5e9, 13e9])
    k_iso = table.shear_density * tables.sound_speed_at(table.shear_density) ** 2
    np.testing.assert_allclose(table.bulk_modulus_isotropic, k_iso)
    np.testing.assert_allclose(table.shear_modulus_from_m_k,
                               0.75 * (np.array([8e9, 15e9, 40e9]) - k_iso))
    k = (np.array([8e9, 15e9, 40e9]) + 2 * np.array([3e9, 5e9, 14e9])) / 3
    g = table.shear_modulus
    np.testing.assert_allclose(table.poisson_ratio, (3 * k - 2 * g) / (2 * (3 * k + g)))


def test_the_strength_tables_round_trip_through_the_eos_file(tmp_path):
    tables = stored_tables_with(TESTS)
    path = tmp_path / "t.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "porous-eos-table"
        f.attrs["format_version"] = "1.0"
        tables.write_groups(f)
    with h5py.File(path, "r") as f:
        assert f["table/strength/yield"].attrs["units"] == "Pa"
        assert f["table/shear_modulus/G"].attrs["units"] == "Pa"
        assert f["table/shear_modulus/density"].attrs["units"] == "kg/m^3"
        assert f["table/strength"].attrs["friction_angle_units"] == "deg"
    back = read_tables(path).strength
    for field in dataclasses.fields(StrengthTable):
        np.testing.assert_array_equal(getattr(back, field.name),
                                      getattr(tables.strength, field.name))
    # a file without the tests reads back without strength: the exporters assume it
    assert EosTables.read_groups(h5py.File(STORED, "r")).strength is None


def test_every_exporter_writes_the_measured_strength(tmp_path):
    tables = stored_tables_with(TESTS)
    measured = granular_strength(tables)
    assert measured.measured
    np.testing.assert_allclose(measured.shear_modulus, [2.5e9, 5e9, 13e9])

    # LS-DYNA MAT 5 (SI): G the largest measured, A0 = 0, J2 = A1 p + A2 p^2 close to Y^2 / 3
    deck = export(tables, "lsdyna", tmp_path / "sand.k", units="SI")
    text = Path(deck).read_text()
    assert "strength MEASURED" in text and "assumption" not in text
    lines = text.splitlines()
    card = lines[lines.index("*MAT_SOIL_AND_FOAM") + 2]
    fields = [float(card[i:i + 10]) for i in range(0, 80, 10)]
    assert fields[2] == pytest.approx(13e9, rel=1e-4)              # G
    a0, a1, a2 = fields[4:7]
    assert a0 == 0.0
    p, y = tables.strength.pressure, tables.strength.yield_stress
    fitted = np.sqrt(3 * (a1 * p + a2 * p ** 2))
    assert np.max(np.abs(fitted - y)) < 0.15 * y.max()

    # OpenRadioss LAW133: the G(rho) and Y(P) functions are the measured knots (read back by
    # the fixed-column reader of test_openradioss)
    starter = Path(export(tables, "openradioss", tmp_path / "sand_0000.rad", units="SI"))
    text = starter.read_text()
    assert "strength MEASURED" in text
    blocks = read_deck(text)
    _, g_rho, g_value = function(blocks, FN_G)
    _, y_p, y_value = function(blocks, FN_Y)
    np.testing.assert_allclose(g_rho, [2000.0, 2200.0, 2500.0], rtol=1e-6)
    np.testing.assert_allclose(g_value, [2.5e9, 5e9, 13e9], rtol=1e-6)
    np.testing.assert_allclose(y_p, p, rtol=1e-6)
    np.testing.assert_allclose(y_value, y, rtol=1e-6)

    # AUTODYN: the granular strength tables follow the EOS
    text = Path(export(tables, "autodyn", tmp_path / "sand.txt", units="SI")).read_text()
    block = text.split("BEGIN YIELD_PRESSURE")[1].split("END YIELD_PRESSURE")[0]
    rows = np.array([[float(v) for v in line.split()[1:]]
                     for line in block.splitlines()[1:] if line.strip()])
    np.testing.assert_allclose(rows[:, 0], p, rtol=1e-6)
    np.testing.assert_allclose(rows[:, 1], y, rtol=1e-6)
    assert "STRENGTH = GRANULAR" in text and "BEGIN SHEAR_MODULUS_DENSITY" in text

    # CSV: the two tables with their units
    text = Path(export(tables, "csv", tmp_path / "sand.csv", units="SI")).read_text()
    assert "# table: strength\npressure [Pa],yield [Pa]" in text
    assert "# table: shear_modulus\ndensity [kg/m^3],G [Pa]" in text


def test_without_triaxial_tests_the_decks_say_the_strength_is_assumed(tmp_path):
    tables = read_tables(STORED)
    text = Path(export(tables, "openradioss", tmp_path / "sand_0000.rad",
                       units="SI")).read_text()
    assert "strength ASSUMED" in text
    text = Path(export(tables, "autodyn", tmp_path / "sand.txt", units="SI")).read_text()
    assert "STRENGTH" not in text


def test_strength_tests_are_kept_resumed_and_the_same_in_a_worker_process(tmp_path):
    """run_protocol with simulation.strength on an 8-sphere RVE: one test per rho_max, stored
    with the branches, read back equal; a resumed run reuses the finished test file; run in a
    worker process it is the same test bit for bit."""
    from porous_eos import simulate as sm
    from porous_eos.branches import Branches
    from porous_eos.meshing import mesh_packing
    from test_simulate import _cubic_packing, _small_config

    cfg = _small_config(rho_max=[2100.0, 2300.0], target_density=2300.0).replace(
        {"simulation": {"strength": {"enabled": True, "max_axial_strain": 0.01}}})
    cfg_workers = cfg.replace({"simulation": {"unloading": {"workers": 2}}})
    mesh = mesh_packing(_cubic_packing(), cfg.mesh)
    logs = []
    branches = sm.run_protocol(mesh, cfg, tmp_path / "work", log=logs.append)
    assert len(branches.triaxial) == 2
    test = branches.triaxial[1]
    assert any(line.startswith("triaxial test 2/2") for line in logs)
    assert test.density == pytest.approx(branches.unloading[1].rho_max, rel=0.01)
    assert test.path["axial_strain"][-1] >= 0.01 or test.peaked
    assert test.failure_deviator > 0 and test.failure_pressure > test.confinement
    assert test.probe["M"] > 0 and np.isfinite(test.probe["G"])
    assert test.attrs["energy_balance_error"] < 0.01
    # the density grows as the sample is squeezed at constant σ3 (a compacting packing)
    assert test.path["density"][-1] > test.path["density"][0]
    branches.save(tmp_path / "b.h5")
    back = Branches.load(tmp_path / "b.h5").triaxial[1]
    np.testing.assert_array_equal(back.path["stress"], test.path["stress"])
    assert back.probe == test.probe and back.attrs == test.attrs

    logs.clear()
    again = sm.run_protocol(mesh, cfg, tmp_path / "work", resume=True, log=logs.append)
    assert not any(line.startswith("triaxial test") for line in logs)
    np.testing.assert_array_equal(again.triaxial[1].path["stress"], test.path["stress"])

    # in worker processes of one thread (as the unloadings): the same test bit for bit
    for f in (tmp_path / "work").glob("triaxial_*.h5"):
        f.unlink()
    logs.clear()
    pooled = sm.run_protocol(mesh, cfg_workers, tmp_path / "work", resume=True,
                             log=logs.append)
    assert sum(line.startswith("triaxial test") for line in logs) == 2
    for a, b in zip(pooled.triaxial, branches.triaxial):
        np.testing.assert_array_equal(a.path["stress"], b.path["stress"])
        assert a.probe == b.probe


@pytest.mark.parametrize("dataset, value, says", [
    ("table/strength/yield", np.nan, "/table/strength/yield holds a value that is not finite"),
    ("table/strength/pressure", -1.0, "/table/strength/pressure must start at 0"),
    ("table/shear_modulus/G", -1.0, "/table/shear_modulus/G must be > 0"),
])
def test_a_broken_strength_table_is_one_clear_line(tmp_path, dataset, value, says):
    from porous_eos.errors import FileFormatError

    path = tmp_path / "t.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "porous-eos-table"
        f.attrs["format_version"] = "1.0"
        stored_tables_with(TESTS).write_groups(f)
        data = f[dataset][()]
        data[0] = value
        f[dataset][...] = data
    with pytest.raises(FileFormatError, match=says.replace("/", "/")):
        read_tables(path)


def test_build_with_strength_writes_the_tables_that_export_then_uses(tmp_path):
    """The README's route: `porous-eos build --strength`, then `porous-eos export`."""
    from click.testing import CliRunner

    from porous_eos.cli import cli

    config = tmp_path / "small.yaml"
    config.write_text("packing:\n  grains: 12\nmesh:\n  elements_per_box: 10\n  cache: false\n"
                      "simulation:\n  strain_rate: 2.0e+4\n  unloadings: 2\n  strength:\n"
                      "    max_axial_strain: 0.01\n")
    out = tmp_path / "s.h5"
    runner = CliRunner()
    result = runner.invoke(cli, ["build", "--config", str(config), "--strength",
                                 "--no-progress", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "strength: 2 triaxial tests" in result.output
    tables = read_tables(out)
    assert tables.strength is not None and len(tables.strength.test_density) == 2
    assert tables.quality["triaxial_tests"].value == 2
    with h5py.File(out, "r") as f:
        assert f["triaxial"].attrs["count"] == 2
    deck = tmp_path / "s.k"
    result = runner.invoke(cli, ["export", str(out), "--format", "lsdyna", "--out", str(deck)])
    assert result.exit_code == 0, result.output
    assert "strength MEASURED by triaxial tests of the RVE" in deck.read_text()
