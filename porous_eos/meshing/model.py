"""The ``GrainMesh`` result of stage 2: every grain piece a separate tetrahedral body."""

from __future__ import annotations

import json
from dataclasses import InitVar, dataclass, field

import numpy as np

from ..errors import FileFormatError
from ..fem.element import tet_volumes
from ..io import write_dataset
from .topology import face_owners, outward_faces

#: Units of the quality report entries (``GrainMesh.quality``), as written to files.
QUALITY_UNITS = {
    "elements": "1", "nodes": "1", "bodies": "1", "spheres": "1", "surface_triangles": "1",
    "elements_per_box": "1", "element_size": "m",
    "exact_volume": "m^3", "mesh_volume": "m^3", "total_volume_error": "1",
    "packing_solid_volume": "m^3", "solid_volume_error": "1",
    "body_volume_error": "1", "worst_body_volume_error": "1",
    "worst_radius_ratio": "1", "min_dihedral_angle": "deg", "max_dihedral_angle": "deg",
    "smallest_element_height": "m", "elements_across_smallest_grain": "1",
    "fallback_bodies": "1",
    "dropped_slivers": "1", "dropped_sliver_volume": "m^3", "dropped_sliver_fraction": "1",
    "trimmed_pieces": "1", "trimmed_volume": "m^3", "trimmed_fraction": "1",
    "faceted_volume": "m^3", "restored_volume": "m^3", "largest_surface_move": "m",
}

#: (name, units) of the array datasets of the ``/mesh`` group.
_ARRAYS = (("nodes", "m"), ("tets", "1"), ("tet_body", "1"), ("node_body", "1"),
           ("surface", "1"), ("surface_body", "1"), ("nodal_volume", "m^3"),
           ("body_sphere", "1"), ("body_shift", "1"), ("body_exact_volume", "m^3"))

MESH_FORMAT_VERSION = "1.0"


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
    quality        dict of the quality report (keys and units: ``QUALITY_UNITS``)
    body_shift     (n_bodies, 3) int8, periodic image of the sphere the body cuts: its centre
                   is centers[body_sphere] + body_shift * box_length
    body_exact_volume  (n_bodies,) float64, m^3, exact volume of sphere image ∩ cube (∩ the
                   deepened cut of a near-tangent face, see meshing.geometry)

    Numbering: tets sorted by the Morton (Z-order) code of their centroid; nodes in order of
    first use by the sorted tets; surface triangles sorted by the Morton code of their centroid.

    ``surface_owner`` (optional, not stored in files): the tet owning each surface triangle,
    as the mesher's :func:`~.topology.boundary_faces` found it; computed once from the tets
    when not given (:meth:`surface_owners`).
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
    body_shift: np.ndarray | None = None
    body_exact_volume: np.ndarray | None = None
    surface_owner: InitVar[np.ndarray | None] = None
    _surface_owner: np.ndarray | None = field(default=None, init=False, repr=False,
                                              compare=False)

    def __post_init__(self, surface_owner=None):
        self._surface_owner = surface_owner
        if self.body_shift is None:
            self.body_shift = np.zeros((len(self.body_sphere), 3), dtype=np.int8)
        if self.body_exact_volume is None:
            self.body_exact_volume = np.full(len(self.body_sphere), np.nan)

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
        """Signed tet volumes (m^3) at the mesh's nodes."""
        return tet_volumes(self.nodes, self.tets)

    def surface_owners(self) -> np.ndarray:
        """The tet owning each surface triangle (n_tris,): the mesher's, or found once."""
        if self._surface_owner is None:
            self._surface_owner = face_owners(self.tets, self.surface)
        return self._surface_owner

    def outward_surface(self, nodes=None) -> np.ndarray:
        """The surface triangles, each ordered so that its right-hand normal at ``nodes``
        (default the mesh's) points away from its owner tet (n_tris, 3) int64."""
        return outward_faces(self.nodes if nodes is None else nodes, self.tets, self.surface,
                             self.surface_owners())

    @property
    def volume(self) -> float:
        return float(self.tet_volumes().sum())

    # ---- HDF5 ---------------------------------------------------------------------------
    def write_group(self, group) -> None:
        """Write into an open HDF5 group (the ``/mesh`` group of any porous-eos file).

        Datasets ``nodes`` (m), ``tets``/``surface`` (0-based node indices), ``tet_body``,
        ``node_body``, ``surface_body``, ``nodal_volume`` (m^3), ``body_sphere``, ``body_shift``
        (box lengths), ``body_exact_volume`` (m^3); attributes ``box_length`` (m),
        ``element_type`` and ``numbering``; subgroup ``quality``: one dataset per report entry,
        each with its ``units``.
        """
        for name, units in _ARRAYS:
            write_dataset(group, name, getattr(self, name), units)
        group.attrs["box_length"] = self.box_length
        group.attrs["box_length_units"] = "m"
        group.attrs["element_type"] = "tetra4"
        group.attrs["numbering"] = "tets by centroid Morton code; nodes by first use"
        group.attrs["format_version"] = MESH_FORMAT_VERSION
        quality = group.require_group("quality")
        for key, value in self.quality.items():
            if key in QUALITY_UNITS:
                write_dataset(quality, key, value, QUALITY_UNITS[key])
            else:  # free-form entries (e.g. the mesh settings) as JSON text
                quality.attrs[key] = json.dumps(value)

    @classmethod
    def read_group(cls, group, origin: str = "file") -> "GrainMesh":
        for name, _ in _ARRAYS:
            if name not in group:
                raise FileFormatError(f"{origin}: /mesh has no {name!r} dataset")
        if "box_length" not in group.attrs:
            raise FileFormatError(f"{origin}: /mesh has no 'box_length' attribute")
        major = str(group.attrs.get("format_version", "1.0")).split(".")[0]
        if major != MESH_FORMAT_VERSION.split(".")[0]:
            raise FileFormatError(f"{origin}: /mesh format_version {group.attrs['format_version']}"
                                  f" is not supported (this version reads {MESH_FORMAT_VERSION})")
        quality = {}
        if "quality" in group:
            q = group["quality"]
            for key in q:
                value = q[key][()]
                quality[key] = value.item() if np.ndim(value) == 0 else value
            for key, value in q.attrs.items():
                quality[key] = json.loads(value)
        arrays = {name: group[name][()] for name, _ in _ARRAYS}
        return cls(box_length=float(group.attrs["box_length"]), quality=quality, **arrays)
