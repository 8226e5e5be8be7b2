"""The RVE's static tangent (porous_eos.fem.tangent) against truths: the elastic cube's moduli,
the contact springs as the derivative of the contact forces, and a floating body that moves
nothing. (Against the unloading stairs' c: tests/test_simulate.py.)"""

from dataclasses import replace

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.fem import walls as wl
from porous_eos.fem.contact.stiffness import spring_stiffness
from porous_eos.fem.solver import FemSolver
from porous_eos.fem.tangent import wall_tangent
from porous_eos.meshing.box import box_tet_mesh
from test_contact_solver import QUARTZ, make_contact, two_body_mesh

import scipy.sparse as sp

AT_REST = wl.WallProgramme(np.array([0.0, 1.0]), np.zeros((2, 6)))


def _precompressed_cube(squeeze=0.97, extra=None):
    """A jittered tet cube of 1 mm squeezed homogeneously by ``squeeze`` on every axis, its walls
    on its faces; ``extra``: nodes and tets of a second body added to the mesh."""
    cube = box_tet_mesh(4, 1e-3, jitter=0.2, seed=3)
    nodes, tets = cube.nodes, cube.tets
    if extra is not None:
        nodes = np.concatenate([nodes, extra[0]])
        tets = np.concatenate([tets, extra[1] + len(cube.nodes)])
    from types import SimpleNamespace
    mesh = SimpleNamespace(nodes=nodes, tets=tets)
    solver = FemSolver(mesh, QUARTZ, AT_REST, load_config().fem, wall_lo=np.zeros(3),
                       wall_hi=np.full(3, 1e-3))
    solver.state.x[:len(cube.nodes)] *= squeeze
    solver.state.wall_hi[:] = 1e-3 * squeeze
    return solver


def test_the_elastic_cube_s_tangent_is_its_constrained_and_lateral_moduli():
    """A homogeneous strain is exact in linear tets: d sigma_i / d eps_j is M = K + 4G/3 on the
    diagonal and lambda = K - 2G/3 off it, at the squeezed geometry, and c = sqrt(K / rho) with
    rho the squeezed cube's density (the true-strain law P = K ln(V0/V): dP/drho = K / rho)."""
    solver = _precompressed_cube()
    t = wall_tangent(solver)
    k, g = QUARTZ.bulk_modulus, QUARTZ.shear_modulus
    expected = np.full((3, 3), k - 2 * g / 3) + np.eye(3) * 2 * g
    assert t.converged
    np.testing.assert_allclose(t.moduli, expected, rtol=1e-7)
    rho = QUARTZ.density / 0.97 ** 3
    assert t.density == pytest.approx(rho, rel=1e-12)
    assert t.sound_speed() == pytest.approx(np.sqrt(k / rho), rel=1e-7)
    # uniaxial strain: the mean stress still rises by K per unit volume strain
    assert t.sound_speed((0,)) == pytest.approx(np.sqrt(k / rho), rel=1e-7)


def test_a_floating_body_moves_no_reaction():
    """A second body that nothing holds (a rattler) makes the matrix singular; the
    regularization fixes its motion without changing the walls' moduli."""
    loose = box_tet_mesh(2, 0.2e-3)
    alone = wall_tangent(_precompressed_cube()).moduli
    with_rattler = wall_tangent(_precompressed_cube(extra=(loose.nodes + 0.4e-3,
                                                           loose.tets))).moduli
    np.testing.assert_allclose(with_rattler, alone, rtol=1e-6)


#: a rough layer that closes by at most 1 nm, nearly closed by the 2 nm squeeze below
CLOSING_LAYER = dict(interface_stiffness=5e13, interface_closure=1e-9)


@pytest.mark.parametrize("layer", [{}, CLOSING_LAYER], ids=["smooth", "closing_layer"])
@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_the_springs_are_the_derivative_of_the_contact_forces(friction, layer):
    """Block B pressed 2 nm into block A, its nodes off A's grid (each node lies behind a face of
    the other block, none on an edge or at a vertex, where a random move would change the
    nearest feature): the springs' stiffness times a small random move is the change of the
    contact forces (central differences), to the turning of the normals, a relative
    gap / h ~ 1e-5. With friction's spring law the move is one step's (v = move / dt from a
    state at rest): the stick springs resist its tangential part, far below the Coulomb cap.
    With a closing rough layer the force is nonlinear in the gap: across the contact it
    stiffens by its tangent dF/dg, well above its secant F/g there."""
    a = box_tet_mesh((4, 4, 2), (1e-3, 1e-3, 0.5e-3))
    b = box_tet_mesh((2, 2, 1), (0.5e-3, 0.5e-3, 0.25e-3))
    xb = b.nodes + [0.28e-3, 0.31e-3, 0.5e-3 - 2e-9]
    mesh = two_body_mesh(a.nodes, a.tets, xb, b.tets.copy(), 1e-3)
    contact = make_contact(mesh, friction=friction, **layer)
    x = mesh.nodes.copy()
    v = np.zeros_like(x)
    nodes, weights, k, k_tangential, k_normal = contact.springs(x, v)
    assert len(k) > 0
    np.testing.assert_array_equal(k_tangential, k_normal if friction else 0.0)
    if layer:
        assert np.all(k_normal > 1.3 * k)
    else:
        np.testing.assert_array_equal(k_normal, k)
    n = 3 * len(x)
    rows, cols, values = spring_stiffness(x, nodes, weights, k, k_tangential, k_normal)
    stiffness = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsr()
    move = np.random.default_rng(0).standard_normal(x.shape) * 1e-13
    dt = 1e-9

    def forces(at):
        term = make_contact(mesh, friction=friction, **layer)
        term.add_forces(x, v, np.zeros_like(x), dt)           # at rest: no stick force yet
        f = np.zeros_like(at)
        term.add_forces(at, (at - x) / dt, f, dt)
        return f

    change = (forces(x + move) - forces(x - move)).ravel() / 2.0
    predicted = -(stiffness @ move.ravel())
    assert np.linalg.norm(change - predicted) < 1e-3 * np.linalg.norm(predicted)
    if friction:   # the stick springs carry a real part of it
        frictionless = spring_stiffness(x, nodes, weights, k)
        without = -(sp.coo_matrix((frictionless[2], frictionless[:2]), shape=(n, n)).tocsr()
                    @ move.ravel())
        assert np.linalg.norm(change - without) > 0.3 * np.linalg.norm(predicted)
    if layer:      # the secant alone misses the stiffening, by 100x the tolerance above
        secant = spring_stiffness(x, nodes, weights, k, k_tangential)
        missed = -(sp.coo_matrix((secant[2], secant[:2]), shape=(n, n)).tocsr() @ move.ravel())
        assert np.linalg.norm(change - missed) > 0.1 * np.linalg.norm(predicted)
    # the term itself is left as it was: its next forces are those of a fresh term
    f_after = np.zeros_like(x)
    contact.add_forces(x, v, f_after)
    f_fresh = np.zeros_like(x)
    make_contact(mesh, friction=friction, **layer).add_forces(x, v, f_fresh)
    np.testing.assert_array_equal(f_after, f_fresh)

