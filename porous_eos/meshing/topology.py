"""Mesh topology helpers over plain arrays: Morton order, boundary faces, lumped volumes."""

from __future__ import annotations

import numpy as np

#: Bits per axis of the Morton code (3 x 21 = 63 bits of a uint64).
MORTON_BITS = 21

#: Faces of a positively oriented tet (n0, n1, n2, n3), each listed so that its right-hand
#: normal points out of the tet: the face opposite n0, n1, n2, n3 in turn.
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Insert two zero bits between each of the low 21 bits of ``v`` (uint64)."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


def morton_codes(points: np.ndarray, box_length: float) -> np.ndarray:
    """Z-order codes of points in [0, L]^3 on a 2^21 grid per axis (uint64)."""
    scale = (1 << MORTON_BITS) / float(box_length)
    q = np.clip(np.floor(np.asarray(points) * scale), 0, (1 << MORTON_BITS) - 1)
    q = q.astype(np.uint64)
    return (_spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1))
            | (_spread_bits(q[:, 2]) << np.uint64(2)))


def morton_order(points: np.ndarray, box_length: float) -> np.ndarray:
    """Permutation sorting points by Morton code; ties keep their input order (stable)."""
    return np.argsort(morton_codes(points, box_length), kind="stable")


def renumber_morton(nodes: np.ndarray, tets: np.ndarray, box_length: float):
    """Elements sorted by the Morton code of their centroid; nodes in order of first use.

    Returns (element order, node old -> new map, node new -> old order). Numbering nodes by first
    use in the sorted element list keeps the nodes of consecutive elements consecutive, which is
    what the gather/scatter of an element loop touches.
    """
    centroids = nodes[tets].mean(axis=1)
    tet_order = morton_order(centroids, box_length)
    flat = tets[tet_order].ravel()
    used, first = np.unique(flat, return_index=True)
    if len(used) != len(nodes):
        raise ValueError(f"{len(nodes) - len(used)} nodes are used by no tetrahedron")
    node_order = used[np.argsort(first, kind="stable")]
    old_to_new = np.empty(len(nodes), dtype=np.int64)
    old_to_new[node_order] = np.arange(len(nodes))
    return tet_order, old_to_new, node_order


def tet_signed_volumes(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    x = nodes[tets]
    return np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]),
                     x[:, 3] - x[:, 0]) / 6.0


def boundary_faces(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces used by exactly one tet, oriented outward from it: (triangles (k, 3), owner tet).

    Bodies share no nodes, so a face used once is on the surface of its own body.
    """
    faces = tets[:, TET_FACES].reshape(-1, 3)            # (4 n_tets, 3), outward per tet
    keys = np.sort(faces, axis=1)
    order = np.lexsort((keys[:, 2], keys[:, 1], keys[:, 0]))
    sk = keys[order]
    same_next = np.all(sk[1:] == sk[:-1], axis=1)
    dup = np.zeros(len(sk), dtype=bool)
    dup[1:] |= same_next
    dup[:-1] |= same_next
    once = order[~dup]
    once.sort()                                          # back to tet order: deterministic
    return faces[once], once // 4


def lumped_volumes(nodes: np.ndarray, tets: np.ndarray, volumes: np.ndarray | None = None):
    """A quarter of each tet's volume to each of its four nodes (m^3)."""
    if volumes is None:
        volumes = tet_signed_volumes(nodes, tets)
    return np.bincount(tets.ravel(), weights=np.repeat(volumes / 4.0, 4), minlength=len(nodes))
