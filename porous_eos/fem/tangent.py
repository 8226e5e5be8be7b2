"""The static tangent of the grains between the walls: how the wall stresses change under a small
move of the walls, the state held at rest (one sparse linear solve, no time stepping).

Assembled from the tets' elastic stiffness at the current positions (element/stiffness.py:
plastic tets unload elastically) and the springs of the force terms that have them (the grain
contact's active penalty springs, contact/stiffness.py). The walls hold, as in the solver, the
normal coordinate of every node on them; their tangential motion is free. A unit compressive
strain of axis j (its high wall moved in by its box size) gives the wall reactions, hence
``moduli[i, j]``: the change of axis i's compressive wall stress per unit strain of axis j (Pa);
the protocol asks for its own move only (all its moving axes at once: one solve).

Left out, together: the elements' initial-stress stiffness, the springs' turning normals and the
change of the wall areas. In a homogeneous state the first and the last cancel exactly
(d(F/A) = dsigma), and the elastic cube's tangent is then K and its constrained modulus exactly
(tests/test_tangent.py); in a packing they leave terms of order stress / modulus.

Nodes that no tet or spring holds in some direction (rattlers, a grain turning about its
contacts' normals) make the matrix singular; a diagonal of 1e-9 of its own (REGULARIZATION)
fixes those motions without moving the reactions (tested).

Solved by conjugate gradients preconditioned with each grain's own block factored exactly: the
whole matrix's sparse LU fills in across the contacts (15 million entries for the 5 000-node
draft RVE near closure), the grains' blocks do not.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .contact.stiffness import edge_spring_stiffness, spring_stiffness
from .element.stiffness import elastic_stiffness

#: the diagonal's share added to the free block (module doc)
REGULARIZATION = 1e-9
#: conjugate gradients: the residual's share of the right-hand side at the end (c then moves by
#: < 1e-6 against 1e-10 on the draft RVE), and the most iterations (a grain-preconditioned RVE
#: takes tens, a loose one near a mechanism hundreds)
CG_TOLERANCE = 1e-6
CG_MAX_ITERATIONS = 2000
#: tets assembled at a time (their 12 x 12 blocks and indices, ~3.5 kB a tet)
ASSEMBLY_TETS = 20000


@dataclass(frozen=True)
class WallTangent:
    """The walls' stiffness at a state (module doc), for the wall moves ``strains``."""

    strains: np.ndarray        # (m, 3): compressive strain of each axis in each wall move
    stress_change: np.ndarray  # (m, 3) Pa: each axis's compressive wall stress change per move
    density: float             # kg/m^3 at the state
    springs: int               # active contact springs in the tangent
    dofs: int                  # free degrees of freedom solved for
    seconds: float             # wall-clock time of the assembly and solve
    iterations: tuple          # conjugate-gradient iterations of each move
    converged: bool            # every move reached CG_TOLERANCE

    @property
    def moduli(self) -> np.ndarray:
        """(3, 3) Pa, d sigma_i / d strain_j (the moves must span the three axes)."""
        return np.linalg.solve(self.strains, self.stress_change).T

    def sound_speed(self, axes=(0, 1, 2)) -> float:
        """c = sqrt(dP/drho) (m/s) for equal strains of ``axes`` (the protocol's moving axes),
        P the mean of the three axes' wall stresses, as the solver's pressure. The move must
        be one of ``strains`` or a combination of them."""
        move = axes_strain(axes)
        weights, *_ = np.linalg.lstsq(self.strains.T, move, rcond=None)
        if not np.allclose(weights @ self.strains, move, atol=1e-12):
            raise ValueError(f"no tangent for a strain of axes {tuple(axes)}")
        dp = float((weights @ self.stress_change).mean())
        return float(np.sqrt(max(dp, 0.0) / (self.density * len(axes))))


def axes_strain(axes) -> np.ndarray:
    """The wall move that strains ``axes`` alike by one (and the others not), as (3,)."""
    move = np.zeros(3)
    move[list(axes)] = 1.0
    return move


def wall_tangent(solver, strains=None) -> WallTangent:
    """The :class:`WallTangent` of ``solver``'s state (a FemSolver, its state left unchanged)
    for the wall moves ``strains`` ((m, 3): each axis's compressive strain, its high wall moved
    in by that share of its size; default the unit strain of each axis alone, which gives the
    moduli). Each move costs one solve."""
    strains = np.eye(3) if strains is None else np.atleast_2d(np.asarray(strains, float))
    start = time.perf_counter()
    s = solver.state
    x = s.x
    n = 3 * len(x)
    body = np.repeat(np.asarray(getattr(solver.mesh, "node_body", np.zeros(len(x), np.int64))), 3)
    stiffness = grains = sp.csr_matrix((n, n))

    def add(rows, cols, values):
        # the whole matrix, and each grain's own block (the preconditioner)
        nonlocal stiffness, grains
        stiffness = stiffness + sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsr()
        same = body[rows] == body[cols]
        grains = grains + sp.coo_matrix((values[same], (rows[same], cols[same])),
                                        shape=(n, n)).tocsr()

    # in slices of tets: the element blocks of a paper-sized RVE would take gigabytes at once
    for first in range(0, len(solver.tets), ASSEMBLY_TETS):
        add(*elastic_stiffness(x, solver.tets[first:first + ASSEMBLY_TETS],
                               solver.material.bulk_modulus, solver.material.shear_modulus))
    springs = 0
    for term in solver.force_terms:
        if hasattr(term, "springs"):
            nodes, weights, k, k_tangential, k_normal = term.springs(x, s.v)
            add(*spring_stiffness(x, nodes, weights, k, k_tangential, k_normal))
            springs += len(k)
        crossed = term.edge_springs(x) if hasattr(term, "edge_springs") else None
        if crossed is not None:
            add(*edge_spring_stiffness(x, *crossed))
            springs += len(crossed[2])

    held = np.zeros(n, dtype=bool)
    wall_nodes = []          # per axis: (nodes on its low wall, on its high wall), held or not
    size = s.wall_hi - s.wall_lo
    tolerance = 1e-12 * float(size.max())
    active = solver.programme.active
    for k in range(3):
        lo = np.flatnonzero(x[:, k] <= s.wall_lo[k] + tolerance) if active[2 * k] \
            else np.zeros(0, np.int64)
        hi = np.flatnonzero(x[:, k] >= s.wall_hi[k] - tolerance) if active[2 * k + 1] \
            else np.zeros(0, np.int64)
        held[3 * lo + k] = held[3 * hi + k] = True
        wall_nodes.append((lo, hi))
    free = np.flatnonzero(~held)
    fixed = np.flatnonzero(held)
    free_rows = stiffness[free]
    k_ff = free_rows[:, free]
    k_ff = (k_ff + sp.diags(REGULARIZATION * k_ff.diagonal())).tocsc()
    k_fh = free_rows[:, fixed]
    moves = np.zeros((n, len(strains)))
    for j in range(3):
        moves[3 * wall_nodes[j][1] + j] = -size[j] * strains[:, j]   # the high wall in
    rhs = -np.asarray(k_fh @ moves[fixed])
    # preconditioner: each grain's own block (its tets, and its share of the springs) factored
    # exactly; no fill between grains, so it stays cheap where the whole matrix's factors do not
    g_ff = grains[free][:, free]
    factors = spla.splu((g_ff + sp.diags(REGULARIZATION * g_ff.diagonal())).tocsc())
    by_grain = spla.LinearOperator(k_ff.shape, matvec=factors.solve, dtype=np.float64)
    iterations, converged = [], True
    for m in range(len(strains)):
        count = [0]
        moves[free, m], info = spla.cg(k_ff, rhs[:, m], M=by_grain, rtol=CG_TOLERANCE,
                                       maxiter=CG_MAX_ITERATIONS,
                                       callback=lambda _: count.__setitem__(0, count[0] + 1))
        iterations.append(count[0])
        converged &= info == 0
    reactions = stiffness @ moves
    areas = np.array([size[1] * size[2], size[0] * size[2], size[0] * size[1]])
    stress_change = np.zeros((len(strains), 3))
    for i in range(3):
        lo, hi = wall_nodes[i]
        on = [f for f, w in ((reactions[3 * lo + i].sum(axis=0), 2 * i),
                             (-reactions[3 * hi + i].sum(axis=0), 2 * i + 1)) if active[w]]
        if on:
            stress_change[:, i] = np.mean(on, axis=0) / areas[i]
    return WallTangent(strains, stress_change, solver.density(), springs, len(free),
                       time.perf_counter() - start, tuple(iterations), bool(converged))
