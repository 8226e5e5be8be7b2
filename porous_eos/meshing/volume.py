"""Give every grain body the solid volume of its packing grain (``mesh.preserve_volume``).

A faceted sphere's chords cut inside it, so a mesh holds less solid than its packing, the less
the finer it is: without a correction the initial density, and with it the whole loading curve,
moves with h. Here each body's spherical-surface nodes move outward, along the radius from the
grain's centre, until the body's tet volume equals its *target*: the exact volume of its piece
(sphere image ∩ cube, see :mod:`.geometry`), times one factor for all bodies that puts back
the dropped slivers and deepened cuts spread evenly, rather than on the few pieces they come
from, which would have to bulge for it. The targets add up to the packing's solid volume, so
every mesh size starts from the packing's porosity.

Constraints, why:

- A node on a flat face of its piece (a wall, or a deepened cut) moves only within that plane:
  the rigid walls are the planes 0 and L.
- A jammed packing's grains touch to round-off. A node moves by at most a third
  of its distance to any other grain's sphere (the neighbour's nodes move by a third of theirs),
  so grains that did not overlap still do not; the outward move goes where grains do not touch.
- Likewise by at most a third of its distance to any face plane of its piece it is not on.

Interior nodes stay put; the move is a few per cent of h, far below the smallest element height
the mesher accepts, and every tet keeps at least half its volume (checked). A body that cannot
reach its target within those limits keeps the largest move that they allow, and its remaining
error is in the quality report.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..fem.element import tet_volumes
from .geometry import SHIFTS

#: The uniform outward move is searched in [0, MAX_MOVE * r]: a grain whose deficit needs more
#: (a tiny, heavily cut piece squeezed between neighbours) keeps what this gives.
MAX_MOVE = 0.1

#: A node is on its sphere when | |x - c| - r | is below this times r (gmsh puts the nodes of the
#: spherical surface on the OpenCASCADE sphere to round-off).
ON_SPHERE = 1e-6

#: A node moves by at most this fraction of its distance to another grain or another face plane.
CLEARANCE_SHARE = 1.0 / 3.0

#: Every tet must keep at least this fraction of its volume.
MIN_TET_VOLUME_RATIO = 0.5


def body_targets(kept, dropped) -> np.ndarray:
    """Target volume (m^3) of each kept piece: its exact volume (sphere image ∩ its box), times
    one factor for all pieces that puts back the volume of the dropped slivers and the deepened
    cuts. The sum over all bodies is the packing's solid volume."""
    exact = np.array([p.volume for p in kept], dtype=np.float64)
    lost = sum(p.cube_volume for p in dropped) + sum(p.cube_volume - p.volume for p in kept)
    return exact * (1.0 + lost / exact.sum())


def restore_volumes(bodies, kept, dropped, centers, radii, box_length):
    """Each body's nodes (new arrays) with its spherical surface moved out to its target.

    bodies: one (nodes (k, 3) m, tets (m, 4) positive, local to the body) per kept piece of
    :func:`~.geometry.cut_pieces`, in the same order; centers/radii the packing's spheres.
    Returns (nodes per body, report): report has ``target_volume`` (per body, m^3),
    ``surface_move`` (per body, the largest node move, m) and ``shortfall`` (per body,
    1 - volume / target).
    """
    targets = body_targets(kept, dropped)
    images = _sphere_images(np.asarray(centers, float), np.asarray(radii, float), box_length)
    moved, moves, shortfall = [], np.zeros(len(kept)), np.zeros(len(kept))
    for b, ((x, tets), piece) in enumerate(zip(bodies, kept)):
        y, moves[b], shortfall[b] = _restore_body(np.asarray(x, dtype=np.float64), tets,
                                                  piece, images, targets[b])
        moved.append(y)
    return moved, {"target_volume": targets, "surface_move": moves, "shortfall": shortfall}


def _sphere_images(centers, radii, box_length):
    """(centres (27 N, 3), radii, sphere index, shift index) of every periodic image."""
    shifted = centers[:, None, :] + SHIFTS[None, :, :] * box_length
    n = len(radii)
    return (shifted.reshape(-1, 3), np.repeat(radii, len(SHIFTS)),
            np.repeat(np.arange(n), len(SHIFTS)), np.tile(np.arange(len(SHIFTS)), n))


def _restore_body(x, tets, piece, images, target):
    """(moved nodes, largest move m, shortfall) of one body; see the module docstring."""
    c = np.asarray(piece.center)
    r = piece.radius
    offset = x - c
    distance = np.linalg.norm(offset, axis=1)
    on_sphere = np.abs(distance - r) < ON_SPHERE * r
    if not on_sphere.any():
        return x, 0.0, 1.0 - tet_volumes(x, tets).sum() / target
    direction = offset[on_sphere] / distance[on_sphere, None]
    p = x[on_sphere]
    lo, hi = np.asarray(piece.lo), np.asarray(piece.hi)
    on_plane = (p == lo) | (p == hi)
    direction = np.where(on_plane, 0.0, direction)
    cap = np.full(len(p), np.inf)
    # Other grains: every image near enough to matter, except this body's own.
    own_shift = int(np.flatnonzero(np.all(SHIFTS == np.asarray(piece.shift), axis=1))[0])
    centres, image_radii, sphere, shift = images
    near = np.linalg.norm(centres - c, axis=1) < r + image_radii + 3 * MAX_MOVE * r
    near &= ~((sphere == piece.sphere) & (shift == own_shift))
    for centre, radius in zip(centres[near], image_radii[near]):
        gap = np.linalg.norm(p - centre, axis=1) - radius
        cap = np.minimum(cap, CLEARANCE_SHARE * np.maximum(gap, 0.0))
    # Face planes of the piece that a node is not on, approached along its direction.
    for k in range(3):
        towards_lo = direction[:, k] < 0
        towards_hi = direction[:, k] > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            cap = np.where(towards_lo, np.minimum(cap, CLEARANCE_SHARE * (p[:, k] - lo[k])
                                                  / -direction[:, k]), cap)
            cap = np.where(towards_hi, np.minimum(cap, CLEARANCE_SHARE * (hi[k] - p[:, k])
                                                  / direction[:, k]), cap)
    volume0 = tet_volumes(x, tets)

    def moved(uniform):
        y = x.copy()
        y[on_sphere] = p + np.minimum(uniform, cap)[:, None] * direction
        return y

    def excess(uniform):
        return tet_volumes(moved(uniform), tets).sum() - target

    def valid(uniform):
        return bool(np.all(tet_volumes(moved(uniform), tets)
                           >= MIN_TET_VOLUME_RATIO * volume0))

    top = MAX_MOVE * r
    if excess(0.0) >= 0.0:
        uniform = 0.0
    elif excess(top) <= 0.0:
        uniform = top
    else:
        uniform = brentq(excess, 0.0, top, xtol=1e-15 * r, rtol=4 * np.finfo(float).eps)
    if not valid(uniform):
        low, high = 0.0, uniform
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if valid(mid) else (low, mid)
        uniform = low
    y = moved(uniform)
    move = float(np.max(np.minimum(uniform, cap) * np.linalg.norm(direction, axis=1)))
    return y, move, 1.0 - tet_volumes(y, tets).sum() / target
