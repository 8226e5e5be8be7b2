"""Set-up of the contact, once per mesh (NumPy): stiffness, masses, surface arrays, areas."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...config.schema import time_step_factor  # noqa: F401 (the config checks it; one home)
from ..element import tet_volumes
from .closest_point import face_normal


class Surface(NamedTuple):
    """The static surface arrays the kernels read (one build to the next and every step)."""
    tris: np.ndarray               # (n_tris, 3) int64, outward by the right-hand rule
    tri_body: np.ndarray           # (n_tris,) int64
    snodes: np.ndarray             # (n_snodes,) int64, the surface nodes, ascending
    snode_body: np.ndarray         # (n_snodes,) int64
    snode_index: np.ndarray        # (n_nodes,) int64, node -> surface-node index (-1: none)
    tri_snode: np.ndarray          # (n_tris, 3) int64, the triangles' surface-node indices
    k_node: np.ndarray             # (n_nodes,) N/m, penalty stiffness (0 off the surface)
    k_layer: np.ndarray            # (n_nodes,) N/m, rough layer's initial stiffness (0: none)
    closure: float                 # m, the layer's largest closure (0: a linear layer)
    node_inv_mass: np.ndarray      # (n_nodes,) 1/kg
    body_inv_mass_max: np.ndarray  # (n_bodies,) 1/kg, of the lightest surface node per body


def surface_arrays(tris, tri_body, node_body, k_face, node_mass, k_interface=None,
                   closure=0.0) -> Surface:
    """The :class:`Surface` of triangles ``tris`` with bodies ``tri_body``, node bodies
    ``node_body``, face stiffness ``k_face`` (N/m) and lumped nodal masses (kg).
    ``k_interface`` (n_nodes,) N/m: each node's spring of a rough surface layer
    (:func:`interface_node_stiffness`), in series with its penalty; None for smooth grains.
    ``closure`` (m): the layer's largest closure, 0 for a linear layer (law.py)."""
    tris = np.ascontiguousarray(tris, dtype=np.int64)
    tri_body = np.ascontiguousarray(tri_body, dtype=np.int64)
    node_body = np.ascontiguousarray(node_body, dtype=np.int64)
    k_face = np.ascontiguousarray(k_face, dtype=np.float64)
    node_mass = np.asarray(node_mass, dtype=np.float64)
    if np.any(node_mass[tris] <= 0):
        raise ValueError("contact: every surface node needs a positive lumped mass")
    with np.errstate(divide="ignore"):
        node_inv_mass = np.where(node_mass > 0, 1.0 / node_mass, 0.0)
    k_node = node_stiffness(tris, k_face, len(node_body))
    k_layer = np.zeros(len(node_body)) if k_interface is None else \
        np.where(k_node > 0, np.asarray(k_interface, dtype=np.float64), 0.0)
    n_bodies = int(tri_body.max()) + 1 if len(tri_body) else 0
    body_inv_mass_max = np.zeros(n_bodies)
    np.maximum.at(body_inv_mass_max, tri_body.repeat(3), node_inv_mass[tris.ravel()])
    snodes = np.unique(tris)
    snode_index = np.full(len(node_body), -1, dtype=np.int64)
    snode_index[snodes] = np.arange(len(snodes))
    return Surface(tris=tris, tri_body=tri_body, snodes=snodes, snode_body=node_body[snodes],
                   snode_index=snode_index, tri_snode=snode_index[tris], k_node=k_node,
                   k_layer=k_layer, closure=float(closure),
                   node_inv_mass=node_inv_mass, body_inv_mass_max=body_inv_mass_max)


def node_stiffness(tris, k_face, n_nodes):
    """Penalty stiffness of each surface node (N/m): the mean of its own faces' k_face (0 for
    nodes off the surface). A node keeps its k whichever face of the other body it meets, so
    the energy 1/2 k g^2 stays continuous when the nearest face changes; a per-face k jumps
    there and, in a graded mesh, pumps energy in at every switch."""
    total = np.bincount(tris.ravel(), np.repeat(k_face, 3), minlength=n_nodes)
    count = np.bincount(tris.ravel(), minlength=n_nodes)
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def interface_node_stiffness(nodes, tris, n_nodes, interface_stiffness):
    """Each surface node's share of a rough layer of normal stiffness ``interface_stiffness``
    per unit area (Pa/m): k_n A_node / 2 (N/m), A_node its tributary area (a third of each of its
    triangles). Half, because the contact is symmetric: at an interface the nodes of both
    sides press, each through its own spring, so the two passes together give k_n per unit
    area of the interface."""
    return 0.5 * float(interface_stiffness) * node_areas(nodes, tris, n_nodes)


def node_areas(nodes, tris, n_nodes):
    """Each node's tributary area (m^2): a third of each of its surface triangles (0 off the
    surface); :func:`tributary_areas` is the same per surface node, in the contact's steps."""
    tris = np.asarray(tris, dtype=np.int64)
    third = np.repeat(triangle_areas(np.asarray(nodes, np.float64), tris) / 3.0, 3)
    return np.bincount(tris.ravel(), third, minlength=n_nodes)


def triangle_areas(x, tris):
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def face_stiffness(nodes, surface, owner_tets, bulk_modulus, penalty_scale):
    """LS-DYNA's default penalty stiffness of a solid segment, k = SLSFAC K A^2 / V (N/m).

    surface (n_tris, 3), owner_tets (n_tris, 4): the tet owning each triangle (V is its
    volume); bulk_modulus: Pa, a number or one value per surface triangle."""
    area = triangle_areas(np.asarray(nodes, np.float64), np.asarray(surface, np.int64))
    volume = np.abs(tet_volumes(np.asarray(nodes, dtype=np.float64),
                                np.asarray(owner_tets, np.int64)))
    return penalty_scale * np.asarray(bulk_modulus, np.float64) * area ** 2 / volume


def surface_element_size(nodes, surface) -> float:
    """Median edge length of the surface triangles (m): the h that scales reach and margin."""
    x = np.asarray(nodes, dtype=np.float64)
    tris = np.asarray(surface, dtype=np.int64)
    edges = np.concatenate([x[tris[:, 1]] - x[tris[:, 0]], x[tris[:, 2]] - x[tris[:, 1]],
                            x[tris[:, 0]] - x[tris[:, 2]]])
    return float(np.median(np.linalg.norm(edges, axis=1)))


@njit(cache=True, error_model="numpy")
def tributary_areas(x, tris, snode_index):
    """A third of the area of each surface triangle to each of its nodes (m^2), per surface
    node (snode_index maps a node to its surface-node index)."""
    area = np.zeros(snode_index.max() + 1 if snode_index.shape[0] else 0)
    for t in range(tris.shape[0]):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        nx, ny, nz = face_normal(x, a, b, c)
        third = math.sqrt(nx * nx + ny * ny + nz * nz) / 6.0
        area[snode_index[a]] += third
        area[snode_index[b]] += third
        area[snode_index[c]] += third
    return area

