"""Edge-to-edge contact (porous_eos/fem/contact/edges.py): crossed surface edges of two grains,
which node-to-surface contact cannot see, are pushed apart.

Truths: two ridges crossed by a known depth with every node outside the other body (the force
is k times the depth, along the common normal, on both edges, and zero without the pass or
when apart); -dE/dx by finite differences; the numba kernels against the brute-force NumPy
reference on random clusters; the static tangent's edge springs against the forces' change.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from porous_eos.fem.contact import reference as ref
from porous_eos.fem.contact.edges import surface_edges
from porous_eos.fem.contact.stiffness import edge_spring_stiffness
from test_contact import LAYERS, _tet_body, assemble, make_contact, numba_forces, random_cluster

H = 1e-4


def crossed_ridges(depth, angle=0.0):
    """Two tets: A's top edge along x at z = 0, B's bottom edge at z = -depth turned by
    ``angle`` from y about z. Every node of each lies outside the other for |depth| << H:
    only the two edges cross (depth > 0) or pass apart (depth < 0)."""
    a = H * np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, -1.0], [0.0, 1.0, -1.0]])
    c, s = np.cos(angle), np.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    b = H * np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    b = b @ turn.T - np.array([0.0, 0.0, depth])
    return assemble([_tet_body(a), _tet_body(b)])


def edge_contact(mesh, on=True, reach=0.1, **layer):
    nodes, tets, tris, node_body, tri_body = mesh
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body, edge_to_edge=on,
                                 edge_penetration_limit=reach, **layer)
    return contact


def test_surface_edges_of_a_tet_and_an_open_surface():
    _, _, tris = _tet_body(H * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]))
    edges = surface_edges(tris, np.zeros(4, np.int64), np.arange(4.0) + 1, np.ones(4))
    assert len(edges.nodes) == 6
    for (i, j), faces in zip(edges.nodes, edges.faces):
        assert all({i, j} <= set(tris[f]) for f in faces) and faces[0] != faces[1]
    np.testing.assert_array_equal(edges.k, np.minimum(edges.nodes[:, 0], edges.nodes[:, 1]) + 1)
    with pytest.raises(ValueError, match="not closed"):
        surface_edges(tris[:3], np.zeros(3, np.int64), np.ones(4), np.ones(4))


@pytest.mark.parametrize("angle", [0.0, 0.4])
def test_crossed_ridges_are_pushed_apart_by_k_times_the_depth(angle):
    depth = 0.02 * H
    mesh = crossed_ridges(depth, angle)
    nodes = mesh[0]
    # node-to-surface alone: blind to the crossing
    f_nodes, _ = numba_forces(edge_contact(mesh, on=False), nodes)
    assert np.all(f_nodes == 0.0)
    contact = edge_contact(mesh)
    f, energy = numba_forces(contact, nodes)
    assert contact.stats().edge_records == 1 and contact.stats().records == 0
    k = contact.edge_pairs.k[contact.edge_pairs.active.astype(bool)][0]
    assert k == pytest.approx(min(contact.surface.k_node[nodes_of] for nodes_of in range(8)))
    # A's edge (nodes 0, 1) down, B's (4, 5) up, k depth each, halved at the crossing's middle
    # of A's edge; no force on the other nodes, none in x or y
    np.testing.assert_allclose(f[[0, 1], 2].sum(), -k * depth, rtol=1e-12)
    np.testing.assert_allclose(f[[4, 5], 2].sum(), k * depth, rtol=1e-12)
    np.testing.assert_allclose(f[0, 2], f[1, 2], rtol=1e-12)
    np.testing.assert_allclose(f[:, :2], 0.0, atol=1e-12 * k * depth)
    assert np.all(f[[2, 3, 6, 7]] == 0.0)
    assert energy == pytest.approx(0.5 * k * depth ** 2, rel=1e-12)
    # moments balance: the two forces act along one line
    np.testing.assert_allclose(np.cross(nodes, f).sum(axis=0), 0.0, atol=1e-12 * k * depth * H)


def test_ridges_apart_or_crossed_deeper_than_reach_are_left_alone():
    for depth in (-0.02 * H, 0.2 * H):
        mesh = crossed_ridges(depth, 0.3)
        contact = edge_contact(mesh)
        f, energy = numba_forces(contact, mesh[0])
        assert contact.edge_records == 0 and energy == 0.0 and np.all(f == 0.0), depth


def test_edge_force_is_minus_energy_gradient():
    mesh = crossed_ridges(0.03 * H, 0.5)
    x0 = mesh[0].copy()
    rng = np.random.default_rng(3)
    x0 += rng.uniform(-0.005, 0.005, x0.shape) * H
    contact = edge_contact(mesh)
    f, _ = numba_forces(contact, x0)
    assert contact.edge_records == 1
    eps = 1e-6 * H
    for node in (0, 1, 4, 5):
        for d in range(3):
            xp, xm = x0.copy(), x0.copy()
            xp[node, d] += eps
            xm[node, d] -= eps
            grad = (numba_forces(contact, xp)[1] - numba_forces(contact, xm)[1]) / (2 * eps)
            assert -grad == pytest.approx(f[node, d], rel=1e-5, abs=1e-9 * np.abs(f).max())


@pytest.mark.parametrize("layer", ["smooth", "closing_layer"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_numba_edges_equal_the_reference_on_random_clusters(seed, layer):
    mesh = random_cluster(seed, jitter=0.15)
    nodes = mesh[0]
    contact = edge_contact(mesh, reach=0.5, **LAYERS[layer])
    f, energy = numba_forces(contact, nodes)
    s = contact.surface
    node_part = ref.contact_forces(nodes, np.zeros_like(nodes), s.tris, s.tri_body, s.snodes,
                                   s.snode_body, s.k_node, s.node_inv_mass, None,
                                   contact.max_omega_dt, contact.reach, k_layer=s.k_layer,
                                   closure=s.closure)
    edge_force, edge_energy, crossed = ref.edge_contact_forces(
        nodes, s.tris, s.tri_body, s.k_node, s.node_inv_mass, None, contact.max_omega_dt,
        contact.edge_reach, k_layer=s.k_layer, closure=s.closure)
    assert crossed > 0 and contact.edge_records == crossed
    scale = np.abs(f).max()
    np.testing.assert_allclose(f, node_part["force"] + edge_force, rtol=1e-9, atol=1e-12 * scale)
    assert energy == pytest.approx(node_part["energy"] + edge_energy, rel=1e-9)


@pytest.mark.parametrize("layer", ["smooth", "closing_layer"])
def test_tangent_edge_springs_match_the_forces_change(layer):
    """Two ridges crossed 0.02 H deep, B moved along their common normal (z) by +-1e-6 H: the
    closest points stay, and the pair's force changes by its spring's k du (central
    differences). With a closing rough layer k is the law's tangent, above its secant F/g."""
    depth = 0.02 * H
    mesh = crossed_ridges(depth, 0.3)
    x = mesh[0]
    contact = edge_contact(mesh, **LAYERS[layer])
    nodes, coef, k = contact.edge_springs(x)
    assert len(k) == 1
    n = 3 * len(x)
    rows, cols, values = edge_spring_stiffness(x, nodes, coef, k)
    stiffness = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsr()
    u = np.zeros_like(x)
    u[4:, 2] = 1e-6 * H
    f0, _ = numba_forces(contact, x)
    secant = np.linalg.norm(contact.edge_pairs.f[contact.edge_pairs.active == 1][0]) / depth
    assert k[0] > 1.05 * secant if layer != "smooth" else k[0] == pytest.approx(secant)
    f1, _ = numba_forces(contact, x + u)
    f2, _ = numba_forces(contact, x - u)
    np.testing.assert_allclose(-(stiffness @ u.ravel()), (f1 - f2).ravel() / 2, rtol=1e-7,
                               atol=1e-10 * np.abs(f0).max())


def test_skipping_pairs_out_of_reach_gives_the_forces_of_evaluating_all():
    """Pairs found farther than reach are skipped until the surface has moved half the excess:
    along a closing trajectory the forces equal a twin's that evaluates every pair every step."""
    mesh = random_cluster(4, jitter=0.15)
    x0 = mesh[0]
    skip, every = edge_contact(mesh, reach=0.3), edge_contact(mesh, reach=0.3)
    every.coherence_skip = False
    centre = x0.mean(axis=0)
    crossed = 0
    for step in range(40):
        x = centre + (x0 - centre) * (1.0 - 0.0015 * step)
        f_skip, e_skip = numba_forces(skip, x)
        f_every, e_every = numba_forces(every, x)
        np.testing.assert_array_equal(f_skip, f_every)
        assert e_skip == e_every
        crossed = max(crossed, skip.edge_records)
    assert crossed > 0 and skip.rebuilds == every.rebuilds
    assert np.any(skip.edge_pairs.clear_until > skip.travel)   # some pairs were skipped
