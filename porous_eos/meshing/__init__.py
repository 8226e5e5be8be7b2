"""Stage 2: each grain piece of the periodic packing, cut by the cube, a tetrahedral body (gmsh).

API: :func:`mesh_packing` (Packing, MeshConfig) -> :class:`GrainMesh`; :func:`write_mesh`
(.vtu / .xdmf / .h5 by suffix); :func:`read_mesh`; ``GrainMesh.write_group / read_group`` for
the ``/mesh`` group of any porous-eos file.
"""

from .export import read_mesh, write_mesh
from .geometry import sphere_box_volume
from .mesher import check_matches, mesh_packing, quality_summary
from .model import GrainMesh

__all__ = ["GrainMesh", "check_matches", "mesh_packing", "quality_summary", "read_mesh",
           "sphere_box_volume", "write_mesh"]
