"""The ``GrainMesh`` result of stage 2: every grain piece a separate tetrahedral body."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class GrainMesh:
    """Linear tetrahedra of all grain bodies in the cube [0, L]^3. Lengths in metres.

    Bodies never share nodes; they interact through contact only. A *body* is one piece
    sphere-or-image ∩ cube; ``body_sphere`` names the packing sphere it comes from.

    nodes          (n_nodes, 3) float64, m
    tets           (n_tets, 4) int64, positively oriented (det[x1-x0, x2-x0, x3-x0] > 0)
    tet_body       (n_tets,) int32, body of each tet
    node_body      (n_nodes,) int32, body of each node
    surface        (n_tris, 3) int64, boundary triangles, outward normal by right-hand rule
    surface_body   (n_tris,) int32
    nodal_volume   (n_nodes,) float64, m^3, lumped (a quarter of each adjacent tet)
    body_sphere    (n_bodies,) int32, packing sphere of each body
    box_length     m
    quality        dict of the quality report (see meshing)
    """

    nodes: np.ndarray
    tets: np.ndarray
    tet_body: np.ndarray
    node_body: np.ndarray
    surface: np.ndarray
    surface_body: np.ndarray
    nodal_volume: np.ndarray
    body_sphere: np.ndarray
    box_length: float
    quality: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_tets(self) -> int:
        return len(self.tets)

    @property
    def n_bodies(self) -> int:
        return len(self.body_sphere)

    def tet_volumes(self) -> np.ndarray:
        x = self.nodes[self.tets]
        return np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]),
                         x[:, 3] - x[:, 0]) / 6.0

    @property
    def volume(self) -> float:
        return float(self.tet_volumes().sum())
