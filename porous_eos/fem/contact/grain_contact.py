"""The contact as a force term of the solver: :class:`GrainContact` and its statistics."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numba
import numpy as np

from .broad_phase import build_candidates, surface_travel, triangle_moves
from .edges import (build_edge_pairs, edge_springs, evaluate_edge_pairs, scatter_edge_forces,
                    surface_edges)
from .narrow_phase import narrow_phase, new_records, scatter_forces
from .setup import (face_stiffness, interface_node_stiffness, surface_arrays,
                    surface_element_size, tributary_areas)


@dataclass(frozen=True)
class ContactStats:
    """Contact statistics at the state of the last :meth:`GrainContact.add_forces`."""
    body_pairs: int          # distinct unordered body pairs in contact
    contact_nodes: int       # distinct surface nodes in contact with some other body
    area: float              # m^2, tributary area of contacting nodes / 2 (both sides counted)
    records: int             # active node-body springs (a node may touch several bodies)
    energy: float            # J, penalty energy 1/2 k g^2 summed (edge springs included)
    rebuilds: int            # broad-phase builds so far
    edge_records: int = 0    # crossed edge pairs pushed apart (contact/edges.py)


class GrainContact:
    """Penalty contact between the bodies of a grain mesh; see :mod:`porous_eos.fem.contact`.

    tris (n_tris, 3) surface triangles (outward by the right-hand rule), tri_body their body,
    node_body (n_nodes,), k_face (n_tris,) N/m (see :func:`face_stiffness`), node_mass (n_nodes,)
    kg (lumped), element_size h (m) scaling reach and margin, config the ``contact`` config
    section (:class:`porous_eos.config.ContactConfig`, the one source of the defaults),
    dt_solid the solid's stable time step (s; None = no stiffness cap), k_interface (n_nodes,)
    N/m the nodes' springs of a rough surface layer in series with the penalty (None: smooth;
    its largest closure is ``config.interface_closure``, law.py).
    """

    def __init__(self, tris, tri_body, node_body, k_face, node_mass, element_size, config, *,
                 dt_solid=None, k_interface=None):
        self.surface = surface_arrays(tris, tri_body, node_body, k_face, node_mass, k_interface,
                                      config.interface_closure)
        self.k_face = np.ascontiguousarray(k_face, dtype=np.float64)
        self.element_size = float(element_size)
        self.reach = config.penetration_limit * self.element_size
        self.margin = config.search_margin * self.element_size
        self.max_omega_dt = float(config.max_omega_dt)
        self.friction = float(config.friction)
        self.friction_velocity = float(config.friction_velocity)
        #: k_t / k of the stick springs; 0 where there are none (frictionless, or the
        #: velocity-regularized law)
        self.stick_ratio = float(config.friction_stiffness) \
            if self.friction > 0.0 and config.friction_law == "spring" else 0.0
        self._stick_restored = None       # a checkpoint's stick forces, for the next build
        #: the edge-to-edge pass (contact/edges.py), None when off
        self.edges = surface_edges(tris, tri_body, self.surface.k_node,
                                   self.surface.node_inv_mass, self.surface.k_layer) \
            if config.edge_to_edge else None
        self.edge_reach = config.edge_penetration_limit * self.element_size
        self.edge_records = 0
        self.set_solid_time_step(dt_solid)
        self.rebuilds = 0
        self.records = 0
        self.energy = 0.0
        self.friction_power = 0.0
        self.friction_work = 0.0
        self._x_build = None
        #: skip records known to be clear (narrow_phase); False evaluates every record every
        #: step (the reference the tests compare the skip against)
        self.coherence_skip = True
        self.travel = 0.0
        #: pieces of the per-step surface-travel loop, one per configured numba thread (its
        #: maxima are exact whatever the split)
        self._chunks = max(1, int(numba.config.NUMBA_NUM_THREADS))

    @classmethod
    def from_mesh(cls, mesh, node_mass, bulk_modulus, config, *, dt_solid=None, nodes=None):
        """From a grain mesh (:class:`~porous_eos.meshing.model.GrainMesh`: its surface owner
        tets and outward surface), the lumped masses (kg), the grains' bulk modulus (Pa) and
        the ``contact`` config section. ``nodes`` (default the mesh's) are the reference
        positions that define A and V in the stiffness and the surface's orientation.
        ``dt_solid``: the solid's stable step min(l/c), s; None leaves k uncapped."""
        nodes = mesh.nodes if nodes is None else nodes
        surface = mesh.outward_surface(nodes)
        k_face = face_stiffness(nodes, surface, mesh.tets[mesh.surface_owners()], bulk_modulus,
                                config.penalty_scale)
        k_interface = interface_node_stiffness(nodes, surface, len(nodes),
                                               config.interface_stiffness) \
            if config.interface_stiffness > 0 else None
        return cls(surface, mesh.surface_body, mesh.node_body, k_face, node_mass,
                   surface_element_size(nodes, surface), config, dt_solid=dt_solid,
                   k_interface=k_interface)

    def set_solid_time_step(self, dt_solid):
        """The solid's stable step (s) that bounds the springs; None removes the cap."""
        self.dt_solid = None if dt_solid is None else float(dt_solid)
        self._cap_coeff = 0.0 if dt_solid is None else \
            self.max_omega_dt ** 2 / (2.0 * self.dt_solid ** 2)

    # ---- broad phase ----------------------------------------------------------------------
    def rebuild(self, x):
        """Build the grid and the candidate lists at positions x."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        s = self.surface
        carried = self._stick_restored if self._x_build is None else self.stick_forces()
        self._stick_restored = None
        self.cand = build_candidates(x, s, self.reach + self.margin)
        self.rec = new_records(len(self.cand.run_snode))
        if carried is not None and len(carried[0]):
            self._place_stick_forces(*carried)
        self.snode_area = tributary_areas(x, s.tris, s.snode_index)
        if self.edges is not None:
            # the node lists' validity rule holds for segments too (edges.py)
            self.edge_pairs = build_edge_pairs(x, self.edges, self.edge_reach + self.margin,
                                               self._cap_coeff)
        self._x_build = x[s.snodes]
        self._x_last = self._x_build.copy()
        self.snode_moved = np.zeros(len(s.snodes))
        self.tri_moved = np.zeros(len(s.tris))
        self.travel = 0.0
        self.rebuilds += 1

    def _run_keys(self) -> np.ndarray:
        """Each record's (surface node, other body) as one int64, increasing with the record:
        a build orders its runs by surface node, then body."""
        s, cand = self.surface, self.cand
        other = s.tri_body[cand.tri[cand.run_start[:-1]]]
        return cand.run_snode * (int(s.tri_body.max()) + 1) + other

    def stick_forces(self):
        """The spring law's live stick forces: (keys (m,) int64 of (surface node, other body),
        forces (m, 3) N on the node). They are the contact's history: a build carries them to
        its new records, a checkpoint keeps them."""
        if self._x_build is None:
            return np.zeros(0, np.int64), np.zeros((0, 3))
        live = np.flatnonzero(np.any(self.rec.stick != 0.0, axis=1))
        return self._run_keys()[live], self.rec.stick[live].copy()

    def _place_stick_forces(self, keys, forces):
        new_keys = self._run_keys()
        # a record in contact is within reach: every new build lists its pair
        if len(new_keys) == 0:
            found = np.zeros(len(keys), bool)
        else:
            at = np.minimum(np.searchsorted(new_keys, keys), len(new_keys) - 1)
            found = new_keys[at] == keys
        if not np.all(found):
            raise RuntimeError(f"{int(np.sum(~found))} stick springs lost their record at a "
                               "contact build (a pair in contact missing from the candidates)")
        self.rec.stick[at] = forces

    def _lists_stale(self, moved2: float) -> bool:
        """Whether candidate lists built where the surface nodes have since moved by at most
        sqrt(moved2) (m) may miss a pair within reach (module broad_phase)."""
        return moved2 > (0.5 * self.margin) ** 2

    # ---- per step ---------------------------------------------------------------------------
    #: key of this term's state in the solver's checkpoint (FemState.terms)
    name = "contact"

    def add_forces(self, x, v, force, dt=0.0, time=0.0):
        """Add the contact forces at positions x, velocities v (n_nodes, 3) into ``force``
        (in place, N); returns the penalty energy (J). ``dt`` (s) integrates friction work.
        The signature of the solver's extra force terms (porous_eos/fem/solver.py); ``time``
        is not used (the forces depend on the state only)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        v = np.ascontiguousarray(v, dtype=np.float64)
        if self._x_build is None:
            self.rebuild(x)
        else:
            moved2, step = surface_travel(x, self._x_build, self._x_last, self.surface.snodes,
                                          self.snode_moved, self._chunks)
            if self._lists_stale(moved2):
                self.rebuild(x)
            else:
                self.travel += step
                triangle_moves(self.surface.tri_snode, self.snode_moved, self.tri_moved)
        if not self.coherence_skip:
            self.rec.clear_until.fill(-np.inf)
        narrow_phase(x, v, self.surface, self.cand, self.rec, self.snode_moved, self.tri_moved,
                     self._cap_coeff, self.reach ** 2, self.friction, self.friction_velocity,
                     self.travel, self.stick_ratio, dt)
        energy, power, self.records = scatter_forces(force, self.surface, self.cand, self.rec,
                                                     self.stick_ratio)
        if self.edges is not None:
            energy += self._edge_forces(x, force, self.edge_pairs)
        self.energy = energy
        self.friction_power = power
        self.friction_work += power * dt
        return energy

    def _evaluate_edges(self, x, pairs, travel=np.inf):
        e = self.edges
        if not self.coherence_skip:
            pairs.clear_until.fill(-np.inf)
        evaluate_edge_pairs(x, self.surface.tris, e.nodes, e.faces, pairs.pairs, pairs.k,
                            pairs.k_layer, self.surface.closure, pairs.cap,
                            self.edge_reach ** 2, pairs.active, pairs.st, pairs.f,
                            pairs.energy, pairs.k_tangent, travel, pairs.clear_until)

    def _edge_forces(self, x, force, pairs) -> float:
        """Evaluate the edge pairs at x and add their forces into ``force``; their energy (J)."""
        self._evaluate_edges(x, pairs, self.travel)
        energy, self.edge_records = scatter_edge_forces(force, self.edges.nodes, pairs.pairs,
                                                        pairs.active, pairs.st, pairs.f,
                                                        pairs.energy)
        return energy

    def edge_springs(self, x):
        """The crossed edge pairs at positions x as springs of the static tangent, found into
        fresh lists (the term is left as it was): (nodes (n, 4), coefficients (n, 4), k (n,)
        N/m), see :func:`.edges.edge_springs`; None when the edge pass is off."""
        if self.edges is None:
            return None
        x = np.ascontiguousarray(x, dtype=np.float64)
        pairs = build_edge_pairs(x, self.edges, self.edge_reach, self._cap_coeff)
        self._evaluate_edges(x, pairs)
        return edge_springs(self.edges, pairs)

    def springs(self, x, v):
        """The springs active at positions x, velocities v, found as :meth:`add_forces` finds
        them but into fresh records, so that the term and its checkpointed state are left as
        they were: (nodes (n, 4) = the node and its face's three, weights (n, 3), k (n,) N/m the
        secant F_n / g, k_t (n,) N/m the stick springs' (0 without them), k_normal (n,) N/m the
        tangent dF_n / dg: k but for a closing layer, law.py). The static tangent's contact part
        (contact/stiffness.py): every spring in contact sticks there, as at the start of an
        unloading, where the tangential forces reverse."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        v = np.ascontiguousarray(v, dtype=np.float64)
        term = self
        snodes = self.surface.snodes
        if self._x_build is None or self._lists_stale(
                np.max(np.sum((x[snodes] - self._x_build) ** 2, axis=1))):
            # its candidate lists may miss a pair now: a copy, built here
            term = copy.deepcopy(self)
            term._x_build = term._stick_restored = None   # no history: only where springs are
            term.rebuild(x)
        rec = new_records(len(term.cand.run_snode))
        # infinite moves: no candidate pruned, every record evaluated
        narrow_phase(x, v, term.surface, term.cand, rec, np.full(len(snodes), np.inf),
                     np.full(len(term.surface.tris), np.inf), term._cap_coeff, term.reach ** 2,
                     term.friction, term.friction_velocity, term.travel)
        active = np.flatnonzero(rec.active)
        s = term.surface
        nodes = np.column_stack([s.snodes[term.cand.run_snode[active]], s.tris[rec.tri[active]]])
        k_normal = rec.k_tangent[active].copy()
        return nodes.astype(np.int64), rec.w[active].copy(), rec.k[active].copy(), \
            self.stick_ratio * k_normal, k_normal

    def state_arrays(self) -> dict:
        """What a checkpoint must keep: the counters, and the stick forces of the spring law.
        The rest of the forces depends on x alone (the candidate lists hold every pair within
        reach whatever the build positions)."""
        keys, forces = self.stick_forces()
        return {"friction_work": np.array([self.friction_work]),
                "rebuilds": np.array([self.rebuilds], dtype=np.int64),
                "stick_keys": keys, "stick_forces": forces}

    def restore_state(self, arrays: dict):
        self.friction_work = float(np.asarray(arrays["friction_work"])[0])
        self.rebuilds = int(np.asarray(arrays["rebuilds"])[0])
        self._x_build = None  # rebuilt at the next step
        if "stick_keys" in arrays:          # absent from checkpoints of before the spring law
            self._stick_restored = (np.asarray(arrays["stick_keys"], dtype=np.int64),
                                    np.asarray(arrays["stick_forces"],
                                               dtype=np.float64).reshape(-1, 3))

    def stats(self) -> ContactStats:
        s = self.surface
        active = self.rec.active.astype(bool) if self._x_build is not None else np.zeros(0, bool)
        run_snode = self.cand.run_snode if self._x_build is not None else np.zeros(0, np.int64)
        snode = np.unique(run_snode[active]) if active.any() else np.zeros(0, np.int64)
        if active.any():
            a = s.snode_body[run_snode[active]]
            b = s.tri_body[self.rec.tri[active]]
            pairs = len(np.unique(np.minimum(a, b) * (s.tri_body.max() + 1) + np.maximum(a, b)))
        else:
            pairs = 0
        return ContactStats(body_pairs=int(pairs), contact_nodes=len(snode),
                            area=float(self.snode_area[snode].sum() / 2.0) if len(snode) else 0.0,
                            records=int(active.sum()), energy=float(self.energy),
                            rebuilds=self.rebuilds, edge_records=int(self.edge_records))

    def contacts(self):
        """Active records as (surface node, triangle, gap m, k N/m the secant F_n / g), sorted
        by (node, body): the same list the NumPy reference returns."""
        if self._x_build is None:
            return []
        rec = self.rec
        return [(int(self.surface.snodes[self.cand.run_snode[r]]), int(rec.tri[r]),
                 float(rec.gap[r]), float(rec.k[r]))
                for r in np.flatnonzero(rec.active)]
