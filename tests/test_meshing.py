"""Stage 2 with gmsh: each grain piece a closed, outward, positively oriented tet body whose
volume matches the exact sphere ∩ cube volume; determinism, cache, files, errors, CLI."""

import dataclasses

import h5py
import meshio
import numpy as np
import pytest
from click.testing import CliRunner

from porous_eos.cli import cli
from porous_eos.config import load_config
from porous_eos.errors import MeshError
from porous_eos.meshing import GrainMesh, mesh_packing, read_mesh, write_mesh
from porous_eos.meshing import gmsh_grain
from porous_eos.meshing.topology import morton_codes
from porous_eos.packing.model import Packing

L = 1.0e-3   # m


def mesh_cfg(**changes):
    cfg = load_config("paper").mesh   # n = 40, the paper's element size
    return dataclasses.replace(cfg, **{"cache": False, "processes": 1, **changes})


def random_packing(n, radius, seed, box=L):
    """Random sequential addition of equal spheres (a stand-in for a real packing)."""
    rng = np.random.default_rng(seed)
    centers = []
    while len(centers) < n:
        p = rng.uniform(0, box, 3)
        d = np.array(centers) - p if centers else np.zeros((0, 3))
        d -= box * np.round(d / box)
        if np.all(np.einsum("ij,ij->i", d, d) >= (2 * radius) ** 2):
            centers.append(p)
    return Packing(np.array(centers), np.full(n, radius), box, seed=seed)


def body_volumes(mesh):
    return np.bincount(mesh.tet_body, weights=mesh.tet_volumes(), minlength=mesh.n_bodies)


def assert_valid_bodies(mesh):
    """Positive tets, bodies disjoint in nodes, closed outward surfaces, consistent arrays."""
    assert np.all(mesh.tet_volumes() > 0)
    # No node shared between bodies: every tet's nodes belong to the tet's body.
    assert np.all(mesh.node_body[mesh.tets] == mesh.tet_body[:, None])
    assert np.all(mesh.node_body[mesh.surface] == mesh.surface_body[:, None])
    # Closed: every directed edge once, and its reverse too -> each edge in exactly two
    # triangles of the body, with opposite orientation.
    t = mesh.surface
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = edges[:, 0] * mesh.n_nodes + edges[:, 1]
    assert len(np.unique(keys)) == len(keys)
    assert np.all(np.isin(edges[:, 1] * mesh.n_nodes + edges[:, 0], keys))
    # Outward: divergence theorem per body, sum (centroid . n) area / 3 = +volume.
    x = mesh.nodes[t]
    flux = np.einsum("ij,ij->i", x.mean(axis=1),
                     np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]) / 2) / 3.0
    from_surface = np.bincount(mesh.surface_body, weights=flux, minlength=mesh.n_bodies)
    np.testing.assert_allclose(from_surface, body_volumes(mesh), rtol=1e-9)
    # Inside the cube, lumped volumes sum to the mesh volume.
    assert mesh.nodes.min() >= 0.0 and mesh.nodes.max() <= mesh.box_length
    assert mesh.nodal_volume.sum() == pytest.approx(mesh.volume, rel=1e-12)


@pytest.fixture(scope="module")
def paper_size_packing():
    """Four grains of the paper's size (80 jammed grains: r = 0.124 L, i.e. 5 h at n = 40)."""
    return random_packing(4, 0.124 * L, seed=5)


@pytest.fixture(scope="module")
def paper_size_mesh(paper_size_packing):
    return mesh_packing(paper_size_packing, mesh_cfg(processes=2))


def test_total_volume_within_one_percent_at_n40(paper_size_packing, paper_size_mesh):
    mesh, packing = paper_size_mesh, paper_size_packing
    # Against the packing's solid volume (4/3 pi r^3 per sphere), not the mesh's own sum.
    assert abs(mesh.volume / packing.solid_volume - 1) < 0.01
    assert mesh.quality["elements_per_box"] == 40
    assert mesh.n_bodies > packing.n          # some grains are cut by the faces


def test_bodies_are_valid(paper_size_mesh):
    assert_valid_bodies(paper_size_mesh)


def test_body_volumes_against_exact(paper_size_packing, paper_size_mesh):
    mesh = paper_size_mesh
    np.testing.assert_allclose(body_volumes(mesh) / mesh.body_exact_volume - 1,
                               mesh.quality["body_volume_error"], atol=1e-12)
    # The bodies of each sphere add up to the whole sphere (periodic images tile it).
    per_sphere = np.bincount(mesh.body_sphere, weights=mesh.body_exact_volume)
    lost = mesh.quality["dropped_sliver_volume"] + mesh.quality["trimmed_volume"]
    assert per_sphere.sum() + lost == pytest.approx(paper_size_packing.solid_volume, rel=1e-12)
    # Whole grains (no cut) are faceted spheres: slightly smaller, well within 1%.
    whole = np.isclose(mesh.body_exact_volume, 4 / 3 * np.pi * (0.124 * L) ** 3, rtol=1e-12,
                       atol=0.0)
    assert whole.any()
    assert np.all(np.abs(mesh.quality["body_volume_error"][whole]) < 0.01)


def test_morton_numbering(paper_size_mesh):
    mesh = paper_size_mesh
    codes = morton_codes(mesh.nodes[mesh.tets].mean(axis=1), mesh.box_length)
    assert np.all(codes[1:] >= codes[:-1])
    _, first = np.unique(mesh.tets.ravel(), return_index=True)
    assert np.all(np.diff(first) > 0)


def test_quality_report(paper_size_mesh):
    q = paper_size_mesh.quality
    assert q["elements"] == paper_size_mesh.n_tets and q["nodes"] == paper_size_mesh.n_nodes
    assert 0 < q["worst_radius_ratio"] <= 1
    assert 0 < q["min_dihedral_angle"] < 70.53 < q["max_dihedral_angle"] < 180
    assert 0 < q["smallest_element_height"] < q["element_size"]
    assert q["elements_across_smallest_grain"] == pytest.approx(2 * 0.124 * 40)


def test_deterministic_and_serial_equals_parallel(paper_size_packing, paper_size_mesh):
    again = mesh_packing(paper_size_packing, mesh_cfg(processes=1))
    for name in ("nodes", "tets", "tet_body", "node_body", "surface", "surface_body",
                 "nodal_volume", "body_sphere", "body_shift", "body_exact_volume"):
        np.testing.assert_array_equal(getattr(again, name), getattr(paper_size_mesh, name),
                                      err_msg=name)


@pytest.mark.parametrize("center, bodies, exact_fraction", [
    ((0.5, 0.5, 0.5), 1, 1.0),       # whole
    ((0.0, 0.5, 0.5), 2, 1 / 2),     # cut by one face: two hemispheres
    ((0.0, 0.0, 0.5), 4, 1 / 4),     # two faces: four quarters
    ((0.0, 0.0, 0.0), 8, 1 / 8),     # three faces: eight octants
])
def test_sphere_cut_by_faces_has_the_exact_volume(center, bodies, exact_fraction):
    r = 0.2 * L
    packing = Packing(np.array([center]) * L, np.array([r]), L)
    mesh = mesh_packing(packing, mesh_cfg())
    assert mesh.n_bodies == bodies
    ball = 4 / 3 * np.pi * r ** 3
    np.testing.assert_allclose(mesh.body_exact_volume, exact_fraction * ball, rtol=1e-12)
    np.testing.assert_allclose(body_volumes(mesh), exact_fraction * ball, rtol=0.01)
    assert_valid_bodies(mesh)
    # The cut faces lie exactly on the cube's faces (the FEM's rigid walls).
    on_face = (mesh.nodes == 0.0) | (mesh.nodes == L)
    assert on_face.any() == (bodies > 1)


def test_off_centre_cut_gives_a_cap_and_its_complement():
    r, d = 0.2 * L, 0.06 * L            # centre 0.06 L inside the face x = 0
    packing = Packing(np.array([[d, 0.5 * L, 0.5 * L]]), np.array([r]), L)
    mesh = mesh_packing(packing, mesh_cfg())
    depth = r - d
    cap = np.pi * depth ** 2 * (3 * r - depth) / 3
    ball = 4 / 3 * np.pi * r ** 3
    by_shift = {tuple(s): v for s, v in zip(mesh.body_shift.tolist(), body_volumes(mesh))}
    assert set(by_shift) == {(0, 0, 0), (1, 0, 0)}
    assert by_shift[(0, 0, 0)] == pytest.approx(ball - cap, rel=0.01)
    assert by_shift[(1, 0, 0)] == pytest.approx(cap, rel=0.03)   # a 0.14 L (5.6 h) cap
    assert_valid_bodies(mesh)


def test_near_tangent_cut_is_deepened():
    """A sphere 0.05 h past a face: its image is a dropped sliver, and the cut of the sphere is
    deepened to 0.25 h, so no tiny flat face forces tiny elements."""
    r = 0.2 * L
    h = L / 40
    packing = Packing(np.array([[r - 0.05 * h, 0.5 * L, 0.5 * L]]), np.array([r]), L)
    mesh = mesh_packing(packing, mesh_cfg())
    q = mesh.quality
    assert mesh.n_bodies == 1 and q["dropped_slivers"] == 1 and q["trimmed_pieces"] == 1
    cap = lambda d: np.pi * d ** 2 * (3 * r - d) / 3          # noqa: E731
    ball = 4 / 3 * np.pi * r ** 3
    assert mesh.body_exact_volume[0] == pytest.approx(ball - cap(0.25 * h), rel=1e-12)
    assert q["dropped_sliver_volume"] == pytest.approx(cap(0.05 * h), rel=1e-9)
    assert q["trimmed_volume"] == pytest.approx(cap(0.25 * h) - cap(0.05 * h), rel=1e-9)
    assert mesh.volume == pytest.approx(mesh.body_exact_volume[0], rel=0.01)
    # The flat face lies on the moved plane x = 0.2 h, and it is not tiny.
    assert mesh.nodes[:, 0].min() == pytest.approx(0.2 * h, rel=1e-12)
    assert q["smallest_element_height"] > 0.1 * h
    assert_valid_bodies(mesh)


def test_touching_spheres_share_no_node():
    r = 0.2 * L
    packing = Packing(np.array([[0.3, 0.5, 0.5], [0.3 + 0.4 * (1 + 1e-9), 0.5, 0.5]]) * L,
                      np.array([r, r]), L)
    mesh = mesh_packing(packing, mesh_cfg(elements_per_box=16))
    assert mesh.n_bodies == 2
    assert_valid_bodies(mesh)


def test_cache_hit_returns_the_same_arrays(tmp_path):
    packing = Packing(np.array([[0.1, 0.5, 0.5]]) * L, np.array([0.2 * L]), L)
    cfg = mesh_cfg(elements_per_box=16, cache=True, cache_dir=str(tmp_path))
    first = mesh_packing(packing, cfg)
    files = list((tmp_path / "meshes").glob("mesh-*.h5"))
    assert len(files) == 1
    second = mesh_packing(packing, cfg)
    for name in ("nodes", "tets", "surface", "tet_body", "nodal_volume", "body_exact_volume"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))
    assert second.quality["total_volume_error"] == first.quality["total_volume_error"]
    # Other settings, another entry.
    mesh_packing(packing, dataclasses.replace(cfg, elements_per_box=14))
    assert len(list((tmp_path / "meshes").glob("mesh-*.h5"))) == 2


def test_unreadable_cache_entry_is_rebuilt(tmp_path):
    packing = Packing(np.array([[0.5, 0.5, 0.5]]) * L, np.array([0.2 * L]), L)
    cfg = mesh_cfg(elements_per_box=12, cache=True, cache_dir=str(tmp_path))
    first = mesh_packing(packing, cfg)
    (entry,) = (tmp_path / "meshes").glob("mesh-*.h5")
    entry.write_bytes(b"truncated")
    again = mesh_packing(packing, cfg)
    np.testing.assert_array_equal(first.tets, again.tets)
    assert h5py.is_hdf5(entry)             # rewritten


def test_hdf5_round_trip_with_units(tmp_path, paper_size_mesh):
    path = write_mesh(paper_size_mesh, tmp_path / "rve.h5")
    back = read_mesh(path)
    for name in ("nodes", "tets", "surface", "nodal_volume", "body_sphere", "body_shift"):
        np.testing.assert_array_equal(getattr(back, name), getattr(paper_size_mesh, name))
    assert back.box_length == paper_size_mesh.box_length
    np.testing.assert_array_equal(back.quality["body_volume_error"],
                                  paper_size_mesh.quality["body_volume_error"])
    with h5py.File(path) as f:
        g = f["mesh"]
        assert g["nodes"].attrs["units"] == "m"
        assert g["nodal_volume"].attrs["units"] == "m^3"
        assert g["quality/smallest_element_height"].attrs["units"] == "m"
        assert all("units" in g[k].attrs for k in g if isinstance(g[k], h5py.Dataset))
        assert g.attrs["box_length_units"] == "m"


@pytest.mark.parametrize("suffix", [".vtu", ".xdmf"])
def test_paraview_export_carries_body_and_sphere_ids(tmp_path, paper_size_mesh, suffix):
    path = write_mesh(paper_size_mesh, tmp_path / f"rve{suffix}")
    m = meshio.read(path)
    np.testing.assert_allclose(m.points, paper_size_mesh.nodes)
    np.testing.assert_array_equal(m.cells_dict["tetra"], paper_size_mesh.tets)
    np.testing.assert_array_equal(m.cell_data["body"][0], paper_size_mesh.tet_body)
    np.testing.assert_array_equal(
        m.cell_data["sphere"][0], paper_size_mesh.body_sphere[paper_size_mesh.tet_body])
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporaries


# ---- bad input: one line naming what to change -----------------------------------------------

def test_overlapping_spheres_are_refused():
    packing = Packing(np.array([[0.3, 0.5, 0.5], [0.6, 0.5, 0.5]]) * L, np.full(2, 0.2 * L), L)
    with pytest.raises(MeshError, match="spheres 0 and 1 overlap"):
        mesh_packing(packing, mesh_cfg())


@pytest.mark.parametrize("radius, box, match", [
    (0.3e-3, 1.0e-3, "must be below half the box length"),
    (0.1e-3, 1.0e3, "are the box length and the radii both in metres"),   # box in mm as m
])
def test_box_length_that_does_not_fit_is_refused(radius, box, match):
    packing = Packing(np.array([[0.5e-3, 0.5e-3, 0.5e-3]]), np.array([radius]), box)
    with pytest.raises(MeshError, match=match):
        mesh_packing(packing, mesh_cfg())


def test_too_coarse_mesh_is_refused_with_the_fix():
    packing = Packing(np.array([[0.5, 0.5, 0.5]]) * L, np.array([0.05 * L]), L)
    with pytest.raises(MeshError) as err:
        mesh_packing(packing, mesh_cfg(elements_per_box=20))    # 2 elements across
    message = str(err.value)
    assert "\n" not in message
    assert "mesh.elements_per_box: 20 is too coarse" in message
    assert "use mesh.elements_per_box >= 30" in message


def test_gmsh_failure_names_the_grain(monkeypatch):
    def broken(task, alg2d, alg3d):
        raise RuntimeError("Invalid boundary mesh (overlapping facets) on surface 3")

    monkeypatch.setattr(gmsh_grain, "_mesh_piece", broken)
    packing = Packing(np.array([[0.5, 0.5, 0.5], [0.1, 0.1, 0.5]]) * L, np.full(2, 0.2 * L), L)
    with pytest.raises(MeshError, match=r"gmsh failed on grain \d .*overlapping facets.*"
                                        r"mesh.elements_per_box"):
        mesh_packing(packing, mesh_cfg(elements_per_box=16))


# ---- CLI -------------------------------------------------------------------------------------

def _write_config(tmp_path, **mesh):
    cfg = tmp_path / "cfg.yaml"
    lines = ["mesh:"] + [f"  {k}: {v}" for k, v in mesh.items()]
    cfg.write_text("\n".join(lines) + "\n")
    return str(cfg)


def test_cli_mesh_writes_the_file_and_a_summary(tmp_path):
    pack = tmp_path / "pack.h5"
    Packing(np.array([[0.1, 0.5, 0.5]]) * L, np.array([0.2 * L]), L, seed=1).save(pack)
    out = tmp_path / "rve.vtu"
    result = CliRunner().invoke(cli, [
        "mesh", str(pack), "--out", str(out), "--elements-per-box", "16", "--no-progress",
        "--config", _write_config(tmp_path, cache="false", processes=1)])
    assert result.exit_code == 0, result.output
    assert "2 bodies (1 grains)" in result.output and "solid volume" in result.output
    assert meshio.read(out).cells_dict["tetra"].shape[1] == 4


def test_cli_mesh_bad_input_is_one_line_and_no_file(tmp_path):
    pack = tmp_path / "pack.h5"
    Packing(np.array([[0.5, 0.5, 0.5]]) * L, np.array([0.05 * L]), L).save(pack)
    out = tmp_path / "rve.h5"
    result = CliRunner().invoke(cli, [
        "mesh", str(pack), "--out", str(out), "--elements-per-box", "12", "--no-progress",
        "--config", _write_config(tmp_path, cache="false", processes=1)])
    assert result.exit_code == 2
    assert result.output.strip().count("\n") == 0
    assert "too coarse" in result.output
    assert not out.exists()
    result = CliRunner().invoke(cli, ["mesh", str(pack), "--out", str(tmp_path / "rve.stl")])
    assert result.exit_code == 2 and "allowed: .vtu, .xdmf, .h5" in result.output


def test_grain_mesh_defaults_for_hand_built_meshes():
    """Other stages build small GrainMesh objects by hand; the new fields have defaults."""
    mesh = GrainMesh(nodes=np.eye(4, 3), tets=np.array([[0, 1, 2, 3]]),
                     tet_body=np.zeros(1, np.int32), node_body=np.zeros(4, np.int32),
                     surface=np.zeros((0, 3), np.int64), surface_body=np.zeros(0, np.int32),
                     nodal_volume=np.zeros(4), body_sphere=np.zeros(1, np.int32), box_length=1.0)
    assert mesh.body_shift.shape == (1, 3)


# ---- mesh.preserve_volume (meshing/volume.py) ---------------------------------------------

@pytest.fixture(scope="module")
def jammed_draft():
    """The draft's jammed 20-grain packing (about 7 contacts per grain closer than 1e-6 r),
    meshed at L/12 as faceted and as volume-preserving."""
    from porous_eos.packing import pack

    cfg = load_config("draft")
    packing = pack(cfg.packing)
    meshes = {flag: mesh_packing(packing, dataclasses.replace(
        cfg.mesh, cache=False, processes=1, preserve_volume=flag)) for flag in (False, True)}
    return packing, meshes


def test_preserved_bodies_hold_the_packing_solid_volume(jammed_draft):
    packing, meshes = jammed_draft
    faceted, preserved = meshes[False], meshes[True]
    h = packing.box_length / 12
    # The faceted mesh misses several per cent of the solid; the preserved one none of it.
    assert faceted.volume / packing.solid_volume - 1 < -0.02
    assert preserved.volume == pytest.approx(packing.solid_volume, rel=1e-9)
    # Every body holds its exact piece volume times one factor (slivers and deepened cuts
    # spread evenly), within the brentq tolerance.
    factor = packing.solid_volume / preserved.body_exact_volume.sum()
    np.testing.assert_allclose(body_volumes(preserved), factor * preserved.body_exact_volume,
                               rtol=1e-9)
    assert np.all(np.abs(preserved.quality["body_volume_error"]) < 1e-9)
    # Same nodes and tets (numbered by the moved centroids, so matched by position); only the
    # spherical surface moved, outward, by a few per cent of h.
    from scipy.spatial import cKDTree

    assert (preserved.n_nodes, preserved.n_tets) == (faceted.n_nodes, faceted.n_tets)
    _, match = cKDTree(faceted.nodes).query(preserved.nodes)
    assert len(np.unique(match)) == faceted.n_nodes
    displacement = preserved.nodes - faceted.nodes[match]
    moved = np.linalg.norm(displacement, axis=1)
    surface = np.zeros(faceted.n_nodes, dtype=bool)
    surface[faceted.surface.ravel()] = True
    assert np.all(moved[~surface[match]] == 0.0)
    np.testing.assert_array_equal(np.sort(match[preserved.tets], axis=1)[
        np.lexsort(np.sort(match[preserved.tets], axis=1).T[::-1])],
        np.sort(faceted.tets, axis=1)[np.lexsort(np.sort(faceted.tets, axis=1).T[::-1])])
    assert 0.01 * h < moved.max() == pytest.approx(preserved.quality["largest_surface_move"])
    assert moved.max() < 0.1 * h
    # Nodes on the walls stay on them, exactly.
    for k in range(3):
        for wall in (0.0, packing.box_length):
            np.testing.assert_array_equal(preserved.nodes[:, k] == wall,
                                          faceted.nodes[match, k] == wall)
    assert_valid_bodies(preserved)
    assert preserved.tet_volumes().min() > 0.5 * faceted.tet_volumes().min()


def test_preserved_grains_that_touch_do_not_overlap(jammed_draft):
    """The outward move stops short of neighbours: at rest no node is inside another body,
    so the contact holds no spring and no energy, as for the faceted mesh."""
    from porous_eos.fem.contact import GrainContact

    _, meshes = jammed_draft
    cfg = load_config("draft").contact
    for flag, mesh in meshes.items():
        contact = GrainContact.from_mesh(mesh, 2650.0 * mesh.nodal_volume, 37.7e9, cfg)
        force = np.zeros_like(mesh.nodes)
        energy = contact.add_forces(mesh.nodes, np.zeros_like(mesh.nodes), force)
        assert contact.records == 0 and energy == 0.0, flag
        assert not force.any(), flag


def test_preserve_volume_off_keeps_the_faceted_mesh(jammed_draft):
    _, meshes = jammed_draft
    q = meshes[False].quality
    assert q["restored_volume"] == 0.0 and q["largest_surface_move"] == 0.0
    assert q["faceted_volume"] == pytest.approx(meshes[False].volume, rel=1e-12)
    assert meshes[True].quality["faceted_volume"] == pytest.approx(q["faceted_volume"],
                                                                    rel=1e-12)
