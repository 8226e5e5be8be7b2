"""Grain-grain penalty contact (porous_eos/fem/contact/), standalone, without the solver.

Truths: the exact closest point on a triangle (enumerated candidates), forces k g per node for
flat faces pressed by a known penetration, Newton's third law and zero net moment, -dE/dx by
finite differences, brute-force broad phase; the numba kernels against the NumPy reference.
"""

from dataclasses import replace

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.fem.contact import (GrainContact, face_stiffness, surface_element_size,
                                    time_step_factor)
from porous_eos.fem.contact import reference as ref
from porous_eos.fem.contact.closest_point import closest_points
from porous_eos.fem.contact.setup import interface_node_stiffness
from porous_eos.meshing.topology import face_owners

# ---------------------------------------------------------------------------------------------
# Test meshes: structured cubes, each hex split into 6 tets (Kuhn), surface oriented outward.
# ---------------------------------------------------------------------------------------------

_KUHN = [(0, 1, 3, 7), (0, 3, 2, 7), (0, 2, 6, 7), (0, 6, 4, 7), (0, 4, 5, 7), (0, 5, 1, 7)]


def cube_body(n, h, origin=(0.0, 0.0, 0.0)):
    """Nodes, positively oriented tets and outward surface triangles of an n^3-hex cube."""
    g = np.arange(n + 1)
    I, J, K = np.meshgrid(g, g, g, indexing="ij")
    nodes = np.stack([I.ravel(), J.ravel(), K.ravel()], axis=1) * h + np.asarray(origin)
    idx = lambda i, j, k: (i * (n + 1) + j) * (n + 1) + k  # noqa: E731
    tets = []
    for i in range(n):
        for j in range(n):
            for k in range(n):
                corner = [idx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
                          for c in range(8)]
                tets += [[corner[a] for a in t] for t in _KUHN]
    tets = np.array(tets, dtype=np.int64)
    x = nodes[tets]
    vol = np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), x[:, 3] - x[:, 0])
    tets[vol < 0] = tets[vol < 0][:, [0, 2, 1, 3]]
    faces, opposite = [], []
    for t in tets:
        for o in range(4):
            faces.append([t[i] for i in range(4) if i != o])
            opposite.append(t[o])
    faces, opposite = np.array(faces), np.array(opposite)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = cnt[inv.ravel()] == 1
    tris, opp = faces[boundary], opposite[boundary]
    a, b, c = nodes[tris[:, 0]], nodes[tris[:, 1]], nodes[tris[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), nodes[opp] - a) > 0
    tris[inward] = tris[inward][:, [0, 2, 1]]
    return nodes, tets, tris


def assemble(bodies):
    """Concatenate bodies given as (nodes, tets, tris) into one mesh with body ids."""
    nodes, tets, tris, node_body, tri_body = [], [], [], [], []
    offset = 0
    for b, (x, t, s) in enumerate(bodies):
        nodes.append(x)
        tets.append(t + offset)
        tris.append(s + offset)
        node_body.append(np.full(len(x), b))
        tri_body.append(np.full(len(s), b))
        offset += len(x)
    return (np.concatenate(nodes), np.concatenate(tets), np.concatenate(tris),
            np.concatenate(node_body), np.concatenate(tri_body))


def rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def random_cluster(seed, n_bodies=4, n=3, h=1e-4, jitter=0.1):
    """Randomly rotated cubes arranged so that neighbours overlap by a fraction of h, with
    jittered nodes: a generic configuration with contacts on faces, edges and vertices."""
    rng = np.random.default_rng(seed)
    bodies = []
    side = n * h
    for b in range(n_bodies):
        x, t, s = cube_body(n, h)
        x = (x - side / 2) @ rotation(rng).T
        centre = np.array([b * side * 0.8, 0.0, 0.0]) + rng.uniform(-0.15, 0.15, 3) * side
        x = x + centre + rng.uniform(-jitter, jitter, x.shape) * h
        bodies.append((x, t, s))
    return assemble(bodies)


def make_contact(nodes, tets, tris, node_body, tri_body, K=37.7e9, rho=2650.0, dt_solid=None,
                 **kw):
    vol = np.abs(np.einsum("ij,ij->i", np.cross(nodes[tets[:, 1]] - nodes[tets[:, 0]],
                                                nodes[tets[:, 2]] - nodes[tets[:, 0]]),
                           nodes[tets[:, 3]] - nodes[tets[:, 0]])) / 6
    mass = np.bincount(tets.ravel(), np.repeat(rho * vol / 4, 4), minlength=len(nodes))
    k_face = face_stiffness(nodes, tris, tets[face_owners(tets, tris)], K, 0.1)
    h = surface_element_size(nodes, tris)
    cfg = replace(load_config().contact, **kw)
    k_interface = interface_node_stiffness(nodes, tris, len(nodes), cfg.interface_stiffness) \
        if cfg.interface_stiffness > 0 else None
    contact = GrainContact(tris, tri_body, node_body, k_face, mass, h, cfg, dt_solid=dt_solid,
                           k_interface=k_interface)
    return contact, k_face, mass


def reference(contact, x, v=None, **kw):
    v = np.zeros_like(x) if v is None else v
    s = contact.surface
    return ref.contact_forces(x, v, s.tris, s.tri_body, s.snodes, s.snode_body, s.k_node,
                              s.node_inv_mass,
                              contact.dt_solid, contact.max_omega_dt, contact.reach,
                              contact.friction, contact.friction_velocity,
                              contact.stick_ratio, k_layer=s.k_layer, closure=s.closure, **kw)


def numba_forces(contact, x, v=None, dt=0.0):
    f = np.zeros_like(x)
    e = contact.add_forces(x, np.zeros_like(x) if v is None else v, f, dt)
    return f, e


# ---------------------------------------------------------------------------------------------
# Closest point on a triangle
# ---------------------------------------------------------------------------------------------

def exact_closest_point(p, a, b, c):
    """Independent truth: the nearest of the in-plane projection (when inside the triangle),
    the clamped projections on the three edges and the three vertices."""
    best, best_d = None, np.inf
    n = np.cross(b - a, c - a)
    proj = p - np.dot(p - a, n) / np.dot(n, n) * n
    A = np.stack([b - a, c - a], axis=1)
    uv = np.linalg.lstsq(A, proj - a, rcond=None)[0]
    cands = [a, b, c]
    if uv[0] >= 0 and uv[1] >= 0 and uv.sum() <= 1:
        cands.append(proj)
    for u, w in ((a, b), (b, c), (c, a)):
        t = np.clip(np.dot(p - u, w - u) / np.dot(w - u, w - u), 0, 1)
        cands.append(u + t * (w - u))
    for q in cands:
        d = np.linalg.norm(p - q)
        if d < best_d:
            best, best_d = q, d
    return best, best_d


def test_closest_point_all_seven_regions_against_exact():
    rng = np.random.default_rng(1)
    m = 3000
    a, b, c = (rng.normal(size=(m, 3)) for _ in range(3))
    centroid = (a + b + c) / 3
    p = centroid + 2.0 * rng.normal(size=(m, 3))
    q_nb, w_nb, region_nb = closest_points(p, a, b, c)
    q_np, w_np, region_np = ref.closest_point_on_triangle(p, a, b, c)
    assert set(region_nb.tolist()) == set(range(7))      # every Voronoi region exercised
    np.testing.assert_array_equal(region_nb, region_np)
    np.testing.assert_allclose(q_nb, q_np, atol=1e-12)
    np.testing.assert_allclose(w_nb.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(w_nb >= -1e-12)
    for i in range(m):
        q, d = exact_closest_point(p[i], a[i], b[i], c[i])
        assert np.linalg.norm(p[i] - q_nb[i]) <= d * (1 + 1e-9) + 1e-12
        np.testing.assert_allclose(q_nb[i], q, atol=1e-9)
    # barycentric consistency
    np.testing.assert_allclose(w_nb[:, :1] * a + w_nb[:, 1:2] * b + w_nb[:, 2:] * c, q_nb,
                               atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Stiffness
# ---------------------------------------------------------------------------------------------

def test_face_stiffness_is_lsdyna_default():
    h, K = 2e-4, 37.7e9
    nodes, tets, tris = cube_body(2, h)
    k = face_stiffness(nodes, tris, tets[face_owners(tets, tris)], K, 0.1)
    # Kuhn tets all have V = h^3/6 and boundary faces A = h^2/2: k = 0.1 K (h^2/2)^2 / (h^3/6)
    np.testing.assert_allclose(k, 0.1 * K * 0.25 * h ** 4 / (h ** 3 / 6), rtol=1e-12)


def test_stiffness_cap_bounds_omega_dt():
    h = 1e-4
    a = cube_body(3, h)
    b = cube_body(3, h, origin=(0.5 * h, 0.5 * h, 3 * h - 0.1 * h))
    mesh = assemble([a, b])
    dt = 1e-9  # small enough to leave k uncapped
    contact, k_face, mass = make_contact(*mesh, dt_solid=dt)
    numba_forces(contact, mesh[0])
    ks = np.array([k for *_, k in contact.contacts()])
    np.testing.assert_allclose(ks, k_face[0], rtol=1e-12)   # all Kuhn faces have the same k
    dt = 1e-6  # far too large: every spring capped to omega dt = beta / sqrt(2)
    contact.set_solid_time_step(dt)
    numba_forces(contact, mesh[0])
    node_body = mesh[3]
    for node, t, gap, k in contact.contacts():
        other = 1 - node_body[node]
        lightest = mass[np.unique(contact.surface.tris[contact.surface.tri_body == other])].min()
        assert k < k_face[t]
        np.testing.assert_allclose(np.sqrt(k * (1 / mass[node] + 1 / lightest)) * dt,
                                   contact.max_omega_dt / np.sqrt(2), rtol=1e-12)
    assert time_step_factor(1.0) == pytest.approx(1 / np.sqrt(1.25))


# ---------------------------------------------------------------------------------------------
# Flat faces pressed by a known penetration
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("gap_fraction", [0.05, 0.3])
def test_flat_faces_force_is_k_g_per_node(gap_fraction):
    n, h = 4, 1e-4
    g = gap_fraction * h
    a = cube_body(n, h)
    # B is larger than A by one cell and shifted half a cell, so every node of A's top face
    # lies strictly inside B's bottom face and B's bottom nodes above A lie inside A's top.
    b = cube_body(n + 1, h, origin=(-0.5 * h, -0.5 * h, n * h - g))
    nodes, tets, tris, node_body, tri_body = assemble([a, b])
    contact, k_face, _ = make_contact(nodes, tets, tris, node_body, tri_body)
    k = k_face[0]
    f, energy = numba_forces(contact, nodes)
    on_a = f[node_body == 0].sum(axis=0)
    on_b = f[node_body == 1].sum(axis=0)
    n_a_nodes, n_b_nodes = (n + 1) ** 2, n ** 2   # A's whole top face; B's nodes over A
    np.testing.assert_allclose(on_a, [0, 0, -(n_a_nodes + n_b_nodes) * k * g], rtol=1e-9,
                               atol=1e-12 * k * h)
    np.testing.assert_allclose(on_a + on_b, 0, atol=1e-9 * k * g)
    assert energy == pytest.approx(0.5 * k * g ** 2 * (n_a_nodes + n_b_nodes), rel=1e-9)
    # every contacting node of A's top is pushed down by k g, each of B's up
    top_a = np.flatnonzero((node_body == 0) & np.isclose(nodes[:, 2], n * h))
    for node, t, gap, kk in contact.contacts():
        assert gap == pytest.approx(g, rel=1e-9)
    nodes_in_contact = {c[0] for c in contact.contacts()}
    assert set(top_a) <= nodes_in_contact
    st = contact.stats()
    assert st.body_pairs == 1
    assert st.contact_nodes == n_a_nodes + n_b_nodes
    # area, by its definition: tributary areas (a third of each adjacent surface triangle) of
    # the contacting nodes, halved
    tributary = np.zeros(len(nodes))
    for tri in tris:
        p0, p1, p2 = nodes[tri]
        tributary[tri] += np.linalg.norm(np.cross(p1 - p0, p2 - p0)) / 6
    assert st.area == pytest.approx(tributary[sorted(nodes_in_contact)].sum() / 2, rel=1e-12)
    # against the true contact area (A's top face, n^2 h^2): the rim nodes also carry a share of
    # the side faces, so the estimate is high by at most perimeter x h / 2
    true_area = (n * h) ** 2
    assert true_area <= st.area <= true_area + 0.5 * (4 * n * h) * h


def test_no_contact_when_apart_and_no_self_contact():
    n, h = 3, 1e-4
    a = cube_body(n, h)
    b = cube_body(n, h, origin=(0, 0, n * h + 0.01 * h))   # a small gap: apart
    mesh = assemble([a, b])
    contact, _, _ = make_contact(*mesh)
    f, e = numba_forces(contact, mesh[0])
    assert e == 0 and not f.any()
    # two overlapping cubes labelled as ONE body: no force (a body never contacts itself)
    b = cube_body(n, h, origin=(0.5 * h, 0.5 * h, n * h - 0.2 * h))
    nodes, tets, tris, node_body, tri_body = assemble([a, b])
    same, _, _ = make_contact(nodes, tets, tris, np.zeros_like(node_body),
                              np.zeros_like(tri_body))
    f, e = numba_forces(same, nodes)
    assert e == 0 and not f.any()
    other, _, _ = make_contact(nodes, tets, tris, node_body, tri_body)
    f, e = numba_forces(other, nodes)
    assert e > 0 and np.abs(f).max() > 0


# ---------------------------------------------------------------------------------------------
# Random configurations: numba == NumPy reference; Newton's third law; moments; symmetry
# ---------------------------------------------------------------------------------------------

#: rough layers for the random clusters (h = 1e-4 m, overlaps of a fraction of h; the penalty
#: there is about 2e14 Pa/m): a linear one, and one that closes by at most h / 20, so that the
#: clusters' gaps reach from its soft start to nearly closed
LAYERS = {"smooth": {}, "linear_layer": dict(interface_stiffness=1e14),
          "closing_layer": dict(interface_stiffness=1e14, interface_closure=5e-6)}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_numba_equals_reference_on_random_clusters(seed, layer):
    mesh = random_cluster(seed)
    nodes = mesh[0]
    contact, _, _ = make_contact(*mesh, dt_solid=2e-9, **LAYERS[layer])
    f, e = numba_forces(contact, nodes)
    r = reference(contact, nodes)
    assert len(r["contacts"]) > 20                              # a configuration with contacts
    assert [c[:2] for c in contact.contacts()] == [c[:2] for c in r["contacts"]]
    scale = np.abs(r["force"]).max()
    np.testing.assert_allclose(f, r["force"], atol=1e-12 * scale, rtol=0)
    assert e == pytest.approx(r["energy"], rel=1e-12)
    # equal and opposite, and moment-free
    np.testing.assert_allclose(f.sum(axis=0), 0, atol=1e-12 * scale)
    torque = np.cross(nodes - nodes.mean(axis=0), f).sum(axis=0)
    assert np.abs(torque).max() < 1e-12 * scale * np.ptp(nodes)


def test_symmetric_under_relabelling_bodies_and_nodes():
    nodes, tets, tris, node_body, tri_body = random_cluster(5)
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body)
    f, e = numba_forces(contact, nodes)
    rng = np.random.default_rng(0)
    perm = rng.permutation(len(nodes))          # new index of each old node
    inv = np.argsort(perm)
    body_map = np.array([2, 0, 3, 1])           # swap roles of the bodies
    tri_order = rng.permutation(len(tris))
    p_nodes = nodes[inv]
    p_tets = perm[tets]
    p_tris = perm[tris][tri_order]
    p_contact, _, _ = make_contact(p_nodes, p_tets, p_tris, body_map[node_body[inv]],
                                   body_map[tri_body[tri_order]])
    pf, pe = numba_forces(p_contact, p_nodes)
    scale = np.abs(f).max()
    np.testing.assert_allclose(pf[perm], f, atol=1e-12 * scale)
    assert pe == pytest.approx(e, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Broad phase and rebuild rule
# ---------------------------------------------------------------------------------------------

def test_broad_phase_finds_exactly_the_brute_force_pairs():
    nodes, tets, tris, node_body, tri_body = random_cluster(7, n_bodies=5)
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body)
    contact.rebuild(nodes)
    found = set()
    for s in range(len(contact.surface.snodes)):
        for c in range(contact.cand.start[s], contact.cand.start[s + 1]):
            found.add((int(contact.surface.snodes[s]), int(contact.cand.tri[c])))
    truth = ref.broad_phase_pairs(nodes, tris, tri_body, contact.surface.snodes,
                                  contact.surface.snode_body,
                                  contact.reach + contact.margin)
    assert len(truth) > 100
    assert found == truth


def test_rebuild_rule_misses_no_contact():
    """Nodes drift by random steps; as long as no node moved more than margin/2 the stale lists
    must give the reference's contacts, and beyond that a rebuild happens."""
    nodes, tets, tris, node_body, tri_body = random_cluster(11)
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body)
    rng = np.random.default_rng(3)
    x = nodes.copy()
    numba_forces(contact, x)
    assert contact.rebuilds == 1
    # bodies move towards each other (so contacts change) plus a random wobble
    drive = np.where(node_body[:, None] % 2 == 0, 1.0, -1.0) * np.array([1.0, 0.3, -0.2])
    step = 0.04 * contact.margin
    seen_rebuild_at, stale_checks = [], 0
    for i in range(60):
        x = x + step * (drive / np.linalg.norm(drive[0]) + 0.5 * rng.uniform(-1, 1, x.shape))
        before = contact.rebuilds
        moved = np.sqrt(((x[contact.surface.snodes] - contact._x_build) ** 2).sum(axis=1)).max()
        f, e = numba_forces(contact, x)
        if contact.rebuilds > before:
            assert moved > 0.5 * contact.margin
            seen_rebuild_at.append(i)
        else:
            assert moved <= 0.5 * contact.margin
        # compare where the lists are stalest (close to the limit) and now and then
        if (contact.rebuilds == before and moved > 0.35 * contact.margin) or i % 15 == 0:
            r = reference(contact, x)
            assert [c[:2] for c in contact.contacts()] == [c[:2] for c in r["contacts"]]
            np.testing.assert_allclose(f, r["force"], atol=1e-12 * max(np.abs(f).max(), 1e-30))
            stale_checks += contact.rebuilds == before
    assert stale_checks >= 5
    assert len(seen_rebuild_at) >= 3      # the motion did force rebuilds


# ---------------------------------------------------------------------------------------------
# Energy consistent with force
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("layer", ["smooth", "closing_layer"])
def test_force_is_minus_energy_gradient(layer):
    nodes, tets, tris, node_body, tri_body = random_cluster(2)
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body, **LAYERS[layer])
    f, _ = numba_forces(contact, nodes)
    rng = np.random.default_rng(4)
    active_nodes = sorted({c[0] for c in contact.contacts()} |
                          {int(j) for c in contact.contacts() for j in tris[c[1]]})
    eps = 1e-6 * contact.element_size
    checked = 0
    for node in rng.choice(active_nodes, size=min(40, len(active_nodes)), replace=False):
        for d in range(3):
            xp, xm = nodes.copy(), nodes.copy()
            xp[node, d] += eps
            xm[node, d] -= eps
            ep = numba_forces(contact, xp)[1]
            em = numba_forces(contact, xm)[1]
            lists = lambda: [c[:2] for c in contact.contacts()]  # noqa: E731
            numba_forces(contact, xp)
            lp = lists()
            numba_forces(contact, xm)
            if lp != lists():
                continue  # the perturbation switched a face: E is not smooth there
            grad = (ep - em) / (2 * eps)
            assert -grad == pytest.approx(f[node, d], rel=1e-5, abs=1e-7 * np.abs(f).max())
            checked += 1
    assert checked > 60


# ---------------------------------------------------------------------------------------------
# Friction
# ---------------------------------------------------------------------------------------------

def test_friction_opposes_sliding_with_mu_times_normal_force():
    n, h, mu = 3, 1e-4, 0.4
    g = 0.1 * h
    a = cube_body(n, h)
    b = cube_body(n + 1, h, origin=(-0.5 * h, -0.5 * h, n * h - g))
    nodes, tets, tris, node_body, tri_body = assemble([a, b])
    contact, k_face, _ = make_contact(nodes, tets, tris, node_body, tri_body, friction=mu,
                                      friction_law="velocity", friction_velocity=1e-6)
    v = np.zeros_like(nodes)
    v[node_body == 1] = [2.0, 1.0, 0.0]                 # B slides over A at sqrt(5) m/s
    f, e = numba_forces(contact, nodes, v, dt=1e-9)
    on_a = f[node_body == 0].sum(axis=0)
    normal = -on_a[2]
    tangential = on_a[:2]
    # A is dragged along B's motion with mu |F_n| (regularisation negligible at 1e-6 m/s)
    np.testing.assert_allclose(tangential, mu * normal * np.array([2, 1]) / np.sqrt(5),
                               rtol=1e-6)
    np.testing.assert_allclose(f.sum(axis=0), 0, atol=1e-9 * normal)
    assert contact.friction_power == pytest.approx(mu * normal * np.sqrt(5), rel=1e-6)
    assert contact.friction_work == pytest.approx(contact.friction_power * 1e-9)
    r = reference(contact, nodes, v)
    np.testing.assert_allclose(f, r["force"], atol=1e-12 * np.abs(f).max())
    assert r["friction_power"] == pytest.approx(contact.friction_power, rel=1e-12)


def _sliding_blocks(mu, g_over_h=0.1):
    """Block B (a cube of 4^3 cells) pressed g into block A (3^3 cells), offset by half a cell:
    A's top nodes lie behind B's bottom and B's bottom nodes behind A's top."""
    n, h = 3, 1e-4
    a = cube_body(n, h)
    b = cube_body(n + 1, h, origin=(-0.5 * h, -0.5 * h, n * h - g_over_h * h))
    nodes, tets, tris, node_body, tri_body = assemble([a, b])
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body, friction=mu)
    return contact, nodes, node_body, g_over_h * h


def test_stick_spring_holds_below_mu_times_normal_force_then_slips_at_it():
    """The spring law, B slid along x over A in steps of delta: each contact's stick force is
    k_t times the slide D while k_t D < mu k g (the blocks stick, elastically), then mu k g
    (Coulomb); the slip dissipates mu N (D - mu g) (the slide past the stick's elastic part,
    k_t = k) and the stored stick energy is what the stick springs hold. The kernel equals the
    plain NumPy reference, history and all."""
    mu, delta, dt = 0.4, 1e-7, 1e-9
    contact, x0, node_body, g = _sliding_blocks(mu)
    assert contact.stick_ratio == 1.0
    upper = node_body == 1
    v = np.zeros_like(x0)
    v[upper, 0] = delta / dt
    stick = {}
    x = x0.copy()
    numba_forces(contact, x, np.zeros_like(x), dt)
    for step in range(1, 61):
        x[upper, 0] += delta
        f, e = numba_forces(contact, x, v, dt)
        r = reference(contact, x, v, dt=dt, stick=stick)
        stick = r["stick"]
        np.testing.assert_allclose(f, r["force"], rtol=0, atol=1e-9 * np.abs(f).max())
        assert e == pytest.approx(r["energy"], rel=1e-9)
        slide = step * delta
        on_a = f[~upper].sum(axis=0)
        normal = -on_a[2]
        k_sum = sum(c[3] for c in contact.contacts())
        assert normal == pytest.approx(k_sum * g, rel=1e-9)
        if slide < mu * g * (1 - 1e-9):      # sticks: the springs' elastic force
            assert on_a[0] == pytest.approx(k_sum * slide, rel=1e-6)
            assert contact.friction_work == 0.0
        else:                                 # slips at mu N
            assert on_a[0] == pytest.approx(mu * normal, rel=1e-9)
    assert contact.friction_work == pytest.approx(mu * normal * (60 * delta - mu * g), rel=1e-6)
    stored = sum(0.5 * np.dot(s_, s_) / k for (node, _), s_ in stick.items()
                 for k in [dict((c[0], c[3]) for c in contact.contacts())[node]])
    assert e - contact.energy == 0.0 and stored > 0
    assert stored == pytest.approx(0.5 * (mu * g) ** 2 * k_sum, rel=1e-6)


def test_stick_springs_survive_a_contact_build_and_a_checkpoint():
    """The stick forces are the contact's history: a build in the middle of it, or a checkpoint
    round trip, changes no force (bit for bit)."""
    nodes, tets, tris, node_body, tri_body = random_cluster(4)
    rng = np.random.default_rng(2)
    v = rng.normal(size=nodes.shape) * 0.05
    terms = [make_contact(nodes, tets, tris, node_body, tri_body, friction=0.3)[0]
             for _ in range(2)]
    x = nodes.copy()
    for step in range(6):
        forces = [numba_forces(term, x, v, 1e-9)[0] for term in terms]
        np.testing.assert_array_equal(forces[0], forces[1])
        x = x + v * 1e-9
        if step == 2:
            terms[1].rebuild(x)
    assert len(terms[0].stick_forces()[0]) > 10
    saved = terms[0].state_arrays()
    fresh = make_contact(nodes, tets, tris, node_body, tri_body, friction=0.3)[0]
    fresh.restore_state(saved)
    np.testing.assert_array_equal(numba_forces(fresh, x, v, 1e-9)[0],
                                  numba_forces(terms[0], x, v, 1e-9)[0])


def test_a_build_that_loses_a_live_stick_spring_says_so():
    """A stick spring is a contact's history: a build whose candidate lists miss its pair
    (here, every pair: block B lifted off beyond reach between builds) stops with the count,
    not a silent reset of the history."""
    mu, delta, dt = 0.4, 1e-8, 1e-9
    contact, x0, node_body, _ = _sliding_blocks(mu)
    upper = node_body == 1
    v = np.zeros_like(x0)
    v[upper, 0] = delta / dt
    x = x0.copy()
    numba_forces(contact, x, np.zeros_like(x), dt)
    x[upper, 0] += delta
    numba_forces(contact, x, v, dt)
    live = len(contact.stick_forces()[0])
    assert live > 0
    x[upper, 2] += 1e-3
    with pytest.raises(RuntimeError, match=f"^{live} stick springs lost their record"):
        contact.rebuild(x)


def test_from_mesh_with_the_config_defaults():
    from porous_eos.meshing.model import GrainMesh
    h = 1e-4
    nodes, tets, tris, node_body, tri_body = assemble(
        [cube_body(3, h), cube_body(3, h, origin=(0.5 * h, 0.5 * h, 2.9 * h))])
    vol = np.einsum("ij,ij->i", np.cross(nodes[tets[:, 1]] - nodes[tets[:, 0]],
                                         nodes[tets[:, 2]] - nodes[tets[:, 0]]),
                    nodes[tets[:, 3]] - nodes[tets[:, 0]]) / 6
    nodal_volume = np.bincount(tets.ravel(), np.repeat(vol / 4, 4), minlength=len(nodes))
    mesh = GrainMesh(nodes, tets, np.repeat(np.arange(2), len(tets) // 2), node_body, tris,
                     tri_body, nodal_volume, np.arange(2), 1.0)
    cfg = load_config().contact
    contact = GrainContact.from_mesh(mesh, 2650 * nodal_volume, 37.7e9, cfg)
    assert contact.reach == pytest.approx(cfg.penetration_limit * h)   # h: median surface edge
    f = np.zeros_like(nodes)
    contact.add_forces(nodes, np.zeros_like(nodes), f)
    # B is shifted by half a cell: 3 x 3 of A's top nodes lie inside B (0.1 h deep) and 3 x 3
    # of B's bottom nodes inside A
    st = contact.stats()
    assert st.contact_nodes == 9 + 9 and st.body_pairs == 1
    np.testing.assert_allclose(f[node_body == 0].sum(axis=0)[2],
                               -18 * face_stiffness(nodes, tris, tets[face_owners(tets, tris)],
                                                    37.7e9, cfg.penalty_scale)[0] * 0.1 * h,
                               rtol=1e-9)


def test_bad_contact_config_is_one_line():
    from porous_eos.errors import ConfigError
    with pytest.raises(ConfigError, match=r"^contact\.friction: -0\.5 must be a number >= 0"):
        load_config(overrides={"contact": {"friction": -0.5}})
    with pytest.raises(ConfigError, match=r"^contact\.friction_law: 'sticky' is not allowed; "
                                          r"allowed: spring, velocity$"):
        load_config(overrides={"contact": {"friction_law": "sticky"}})
    # a stick spring stiffer than the penalty would shorten the stable step
    with pytest.raises(ConfigError, match=r"^contact\.friction_stiffness: 1\.5 must be a number "
                                          r"> 0 and <= 1$"):
        load_config(overrides={"contact": {"friction_stiffness": 1.5}})
    # a closure belongs to a layer
    with pytest.raises(ConfigError, match=r"^contact\.interface_closure: 1e-06 m needs a rough "
                                          r"layer, contact\.interface_stiffness > 0 Pa/m"):
        load_config(overrides={"contact": {"interface_closure": 1e-6}})
    assert load_config(overrides={"contact": {"interface_closure": 1e-6,
                                              "interface_stiffness": 2e14}}) \
        .contact.interface_closure == 1e-6


def test_from_mesh_orients_an_inward_surface_outward():
    """A mesher handing over inward triangles must not turn contact into attraction."""
    from porous_eos.fem.element import nodal_volumes
    from porous_eos.meshing.model import GrainMesh
    nodes, tets, tris, node_body, tri_body = random_cluster(9)
    flipped = tris[:, [0, 2, 1]].copy()
    flipped[::3] = tris[::3]                      # a mix of both orientations
    volume = nodal_volumes(nodes, tets, len(nodes))
    mesh = GrainMesh(nodes, tets, node_body[tets[:, 0]], node_body, flipped, tri_body, volume,
                     np.arange(node_body.max() + 1), 1.0)
    contact = GrainContact.from_mesh(mesh, 2650 * volume, 37.7e9, load_config().contact)
    np.testing.assert_array_equal(contact.surface.tris, tris)


def test_checkpoint_state_round_trip_gives_the_same_forces():
    nodes, tets, tris, node_body, tri_body = random_cluster(4)
    contact, _, _ = make_contact(nodes, tets, tris, node_body, tri_body, friction=0.3,
                                 friction_law="velocity")
    v = np.random.default_rng(1).normal(size=nodes.shape)
    f1, _ = numba_forces(contact, nodes, v, dt=1e-9)
    saved = contact.state_arrays()
    fresh, _, _ = make_contact(nodes, tets, tris, node_body, tri_body, friction=0.3,
                                 friction_law="velocity")
    fresh.restore_state(saved)
    assert fresh.friction_work == contact.friction_work > 0
    f2, _ = numba_forces(fresh, nodes, v, dt=1e-9)
    np.testing.assert_array_equal(f1, f2)


def _tet_body(nodes):
    nodes = np.asarray(nodes, float)
    tet = np.array([[0, 1, 2, 3]])
    if np.dot(np.cross(nodes[1] - nodes[0], nodes[2] - nodes[0]), nodes[3] - nodes[0]) < 0:
        tet = np.array([[0, 2, 1, 3]])
    faces = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
    tris = tet[0][faces]
    a, b, c = nodes[tris[:, 0]], nodes[tris[:, 1]], nodes[tris[:, 2]]
    centre = nodes.mean(axis=0)
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), centre - a) > 0
    tris[inward] = tris[inward][:, [0, 2, 1]]
    return nodes, tet, tris


def test_node_outside_a_sharp_convex_edge_is_not_in_contact():
    """Off a sharp edge (interior dihedral angle < 90 degrees, as at the rim of a grain cap cut
    by the box) a node can lie behind the plane of one adjacent face yet outside the body: the
    pseudo-normal test keeps it out of contact; the same node just inside is in contact."""
    h = 1e-4
    a = h * np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, np.sqrt(3) / 2, 0.0],
                      [0.5, np.sqrt(3) / 6, np.sqrt(2.0 / 3.0)]])
    body, tet, tris = _tet_body(a)
    edge_mid = 0.5 * (a[0] + a[1])          # edge shared by faces (0,1,2) and (0,1,3)
    x = body
    normals = []
    for tri in tris:
        n = np.cross(x[tri[1]] - x[tri[0]], x[tri[2]] - x[tri[0]])
        if set(tri) >= {0, 1}:
            normals.append(n / np.linalg.norm(n))
    n1, n2 = normals
    outward = n1 + 4.0 * n2                  # in the edge's normal cone, tilted towards n2
    outward /= np.linalg.norm(outward)
    assert np.dot(outward, n1) < 0 < np.dot(outward, n2)  # behind one face's plane only
    for sign, in_contact in ((+1.0, False), (-1.0, True)):
        p = edge_mid + sign * 0.02 * h * (outward if sign > 0 else (n1 + n2) / np.linalg.norm(n1 + n2))
        probe = _tet_body(p + h * np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]])
                          * np.sign(sign) + 0.0)
        nodes, tets, surf, node_body, tri_body = assemble([(body, tet, tris), probe])
        contact, _, _ = make_contact(nodes, tets, surf, node_body, tri_body)
        f, _ = numba_forces(contact, nodes)
        np.testing.assert_allclose(f, reference(contact, nodes)["force"], rtol=1e-9, atol=1e-15)
        pushed = np.linalg.norm(f[len(body)]) > 0   # the probe's node at p
        assert pushed == in_contact, sign
