"""Exact geometry of the RVE cut: which sphere images meet the cube, their volumes, slivers.

Exact volume of sphere ∩ box
----------------------------
``sphere_box_volume`` integrates, over z, the *exact* area of the disk (the sphere's slice at
height z) ∩ the box's rectangle. That area has a closed form (``disk_rectangle_area``, inclusion–
exclusion of four disk ∩ quadrant areas, each from the primitive of sqrt(ρ² − x²)). As a
function of z it is analytic between the heights where the slice circle becomes tangent to an
edge line or passes through a corner of the rectangle (or the box's own z limits); at those
heights it has half-integer power singularities, (z − z_b)^{k/2}. The integral is split there,
and on each piece the map z = a + (b − a)(3s² − 2s³), whose derivative vanishes at both ends,
turns those singularities into analytic functions of s, so 48-point Gauss–Legendre gives the
volume to round-off (tests: full sphere, hemisphere, quarter, octant and caps, against their
closed forms, to 1e-12).

Pieces and the sliver rule
--------------------------
A sphere whose diameter is below L/2 (the packing guarantees it) meets the cube [0, L]^3 only
through images shifted by -1, 0 or +1 box lengths along each axis. Each image that meets the
cube gives one piece = image ∩ cube. The *thickness* of a piece is the smallest of

- its extents along x, y and z (exact: the ball ∩ box is convex, its extreme along axis k is
  reached at the point of the box closest to the centre in the other two coordinates), and
- for an image whose centre lies outside the cube, its depth r - dist(centre, cube), the
  width of the piece along the direction from the centre to the nearest point of the cube.

A piece with thickness below ``sliver_fraction * h`` is dropped and its exact volume is reported
as dropped; such a piece could only be meshed by elements much flatter than h, whose stable
time step would throttle the explicit solver.

The other side of such a near-tangent cut is the large piece, which the face cuts by less than
``sliver_fraction * h``: its flat face is a tiny disc (radius sqrt(2 r δ)), which forces tiny
elements just as badly. That cut is *deepened*: the face of the piece's box is moved inward so
that it cuts the image at depth ``sliver_fraction * h`` (a disc of radius about
sqrt(2 r sliver_fraction h), 1.6 h for r = 5 h). The piece then stops a little short of the wall
(by at most ``sliver_fraction * h``) instead of poking through it; the cap cut off is reported
as trimmed volume, with the dropped volume. Exact volumes are those of the trimmed pieces.

The same happens at an edge of the cube that passes within ``sliver_fraction * h`` of the sphere
(just inside or just outside it: a very short edge, or a narrow strip of sphere between two
faces): where the centre lies between both faces' planes, the face needing the smaller move is
moved inward until the edge passes ``sliver_fraction * h`` inside the sphere. Near-tangent
corners are not treated; they are rarer and cost less.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np

#: Image shifts (in box lengths) tried for every sphere, in the fixed order that numbers bodies.
SHIFTS = np.array(list(product((-1, 0, 1), repeat=3)), dtype=np.int64)

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(48)
_S = 0.5 * (_GL_NODES + 1.0)                        # Gauss points on [0, 1]
_MAP = 3.0 * _S ** 2 - 2.0 * _S ** 3                 # z = a + (b - a) * _MAP
_MAP_WEIGHTS = 0.5 * _GL_WEIGHTS * 6.0 * _S * (1.0 - _S)   # ds weight times dz/ds / (b - a)


def _primitive(x, rho):
    """P(x) = integral_0^x sqrt(rho^2 - t^2) dt for |x| <= rho (odd in x)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(rho > 0, np.clip(x / np.where(rho > 0, rho, 1.0), -1.0, 1.0), 0.0)
    return 0.5 * rho ** 2 * (t * np.sqrt(np.maximum(1.0 - t * t, 0.0)) + np.arcsin(t))


def _disk_quadrant_area(x, y, rho):
    """Area of the disk |(X, Y)| <= rho ∩ {X <= x, Y <= y} (centred at the origin).

    F = integral over X in [-rho, min(x, rho)] of (s + clip(y, -s, s)), s = sqrt(rho^2 - X^2);
    the clip switches between y and sign(y) s where s = |y|, i.e. at X = ±w, w = sqrt(rho^2 - y^2).
    """
    xe = np.clip(x, -rho, rho)
    quarter = 0.25 * np.pi * rho ** 2
    w = np.sqrt(np.maximum(rho ** 2 - y ** 2, 0.0))
    m1 = np.minimum(xe, -w)
    m3 = np.maximum(xe, w)
    return (_primitive(xe, rho) + quarter
            + np.sign(y) * (_primitive(m1, rho) + quarter + _primitive(m3, rho)
                            - _primitive(w, rho))
            + y * (np.clip(xe, -w, w) + w))


def disk_rectangle_area(rho, x0, x1, y0, y1):
    """Exact area of a disk of radius ``rho`` centred at the origin ∩ [x0, x1] × [y0, y1]."""
    return (_disk_quadrant_area(x1, y1, rho) - _disk_quadrant_area(x0, y1, rho)
            - _disk_quadrant_area(x1, y0, rho) + _disk_quadrant_area(x0, y0, rho))


def sphere_box_volume(center, radius: float, lo, hi) -> float:
    """Volume of the ball |x - center| <= radius ∩ the box [lo, hi] (numerically exact)."""
    c = np.asarray(center, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64) - c
    hi = np.asarray(hi, dtype=np.float64) - c
    r = float(radius)
    za, zb = max(lo[2], -r), min(hi[2], r)
    if not za < zb or np.any(lo[:2] >= r) or np.any(hi[:2] <= -r):
        return 0.0
    # Heights where the slice circle (radius sqrt(r^2 - z^2)) is tangent to an edge line of the
    # rectangle or passes through one of its corners: the integrand is analytic between them.
    dists = [abs(lo[0]), abs(hi[0]), abs(lo[1]), abs(hi[1])]
    dists += [np.hypot(x, y) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]
    breaks = [za, zb, 0.0]
    for d in dists:
        if d < r:
            zd = np.sqrt(r * r - d * d)
            breaks += [zd, -zd]
    knots = np.unique(np.clip(breaks, za, zb))
    total = 0.0
    for a, b in zip(knots[:-1], knots[1:]):
        if b <= a:
            continue
        z = a + (b - a) * _MAP
        rho = np.sqrt(np.maximum(r * r - z * z, 0.0))
        area = disk_rectangle_area(rho, lo[0], hi[0], lo[1], hi[1])
        total += (b - a) * float(np.dot(_MAP_WEIGHTS, area))
    return total


def distance_to_box(center, lo, hi) -> float:
    c = np.asarray(center, dtype=np.float64)
    gap = np.maximum(np.maximum(np.asarray(lo) - c, c - np.asarray(hi)), 0.0)
    return float(np.sqrt(np.dot(gap, gap)))


def piece_thickness(center, radius: float, lo, hi) -> float:
    """Thickness of ball ∩ box as defined by the sliver rule (module docstring); 0 if empty."""
    c = np.asarray(center, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    gap = np.maximum(np.maximum(lo - c, c - hi), 0.0)
    dist = float(np.sqrt(np.dot(gap, gap)))
    if dist >= radius:
        return 0.0
    # The depth along the direction to the nearest box point counts only for an outside centre.
    depth = radius - dist if dist > 0.0 else np.inf
    extents = []
    for k in range(3):
        off2 = float(np.dot(gap, gap) - gap[k] ** 2)   # squared offset in the other two axes
        half = np.sqrt(max(radius * radius - off2, 0.0))
        extents.append(min(hi[k], c[k] + half) - max(lo[k], c[k] - half))
    return float(min(min(extents), depth))


@dataclass(frozen=True)
class Piece:
    """One body: the image of sphere ``sphere`` shifted by ``shift`` box lengths, ∩ its box.

    The box is the cube [0, L]^3, except where a near-tangent cut was deepened (``trimmed``).
    """

    sphere: int
    shift: tuple[int, int, int]
    center: tuple[float, float, float]   # m, centre of the image (may lie outside the cube)
    radius: float                        # m
    lo: tuple[float, float, float]       # m, the box the image is cut by
    hi: tuple[float, float, float]       # m
    volume: float                        # m^3, exact volume of image ∩ box
    cube_volume: float                   # m^3, exact volume of image ∩ cube (before trimming)
    thickness: float                     # m, as in the sliver rule

    @property
    def trimmed(self) -> bool:
        return self.volume != self.cube_volume


def trimmed_box(center, radius: float, box_length: float, min_thickness: float):
    """The cube, with each face that the image crosses by less than ``min_thickness`` moved
    inward to cut the image at depth ``min_thickness`` (see the module docstring)."""
    lo, hi = np.zeros(3), np.full(3, float(box_length))
    for k in range(3):
        past_hi = center[k] + radius - hi[k]        # how far the image pokes past x_k = L
        if 0.0 < past_hi < min_thickness:
            hi[k] = center[k] + radius - min_thickness
        past_lo = lo[k] - (center[k] - radius)      # ... and past x_k = 0
        if 0.0 < past_lo < min_thickness:
            lo[k] = center[k] - radius + min_thickness
    _deepen_near_tangent_edges(np.asarray(center, dtype=np.float64), radius, lo, hi,
                               min_thickness)
    return lo, hi


def _deepen_near_tangent_edges(c, radius: float, lo, hi, min_thickness: float) -> None:
    """An edge of the box that passes within ``min_thickness`` of the sphere (just inside or
    just outside) leaves a narrow strip of spherical surface between the two faces' circles, or
    a very short edge, either of which forces tiny elements. Where the centre lies between the
    planes of both faces, the face whose move is smaller is moved inward (towards the centre)
    until the edge passes ``min_thickness`` inside the sphere. ``lo``/``hi`` change in place.
    """
    for m in range(3):                      # the edge runs along axis m
        j, k = [a for a in range(3) if a != m]
        gap_m = max(lo[m] - c[m], c[m] - hi[m], 0.0)
        for pj in ("lo", "hi"):
            for pk in ("lo", "hi"):
                planes = {j: lo[j] if pj == "lo" else hi[j], k: lo[k] if pk == "lo" else hi[k]}
                if not all(lo[a] <= c[a] <= hi[a] for a in (j, k)):
                    continue
                a = {axis: abs(c[axis] - plane) for axis, plane in planes.items()}
                if max(a.values()) >= radius:
                    continue                # a face that does not cut the sphere
                distance = np.sqrt(a[j] ** 2 + a[k] ** 2 + gap_m ** 2)
                if abs(distance - radius) >= min_thickness:
                    continue
                target2 = (radius - min_thickness) ** 2 - gap_m ** 2
                moves = {}
                for axis, other in ((j, k), (k, j)):
                    if target2 > a[other] ** 2:
                        moves[axis] = a[axis] - np.sqrt(target2 - a[other] ** 2)
                if not moves:
                    continue
                axis = min(moves, key=lambda ax: (moves[ax], ax))
                side = pj if axis == j else pk
                if side == "lo":
                    lo[axis] += moves[axis]
                else:
                    hi[axis] -= moves[axis]


def cut_pieces(centers: np.ndarray, radii: np.ndarray, box_length: float,
               min_thickness: float) -> tuple[list[Piece], list[Piece]]:
    """All sphere images meeting [0, L]^3, split into (kept, dropped as slivers).

    Order: by sphere, then by shift in :data:`SHIFTS` order — the body numbering.
    """
    L = float(box_length)
    cube_lo, cube_hi = np.zeros(3), np.full(3, L)
    kept, dropped = [], []
    for i, (c, r) in enumerate(zip(np.asarray(centers, float), np.asarray(radii, float))):
        for shift in SHIFTS:
            ci = c + shift * L
            if distance_to_box(ci, cube_lo, cube_hi) >= r:
                continue
            cube_volume = sphere_box_volume(ci, r, cube_lo, cube_hi)
            thickness = piece_thickness(ci, r, cube_lo, cube_hi)
            if thickness < min_thickness:
                lo, hi, volume = cube_lo, cube_hi, cube_volume
            else:
                lo, hi = trimmed_box(ci, r, L, min_thickness)
                trimmed = bool(np.any(lo != cube_lo) or np.any(hi != cube_hi))
                volume = sphere_box_volume(ci, r, lo, hi) if trimmed else cube_volume
                thickness = piece_thickness(ci, r, lo, hi) if trimmed else thickness
            piece = Piece(sphere=i, shift=tuple(int(s) for s in shift),
                          center=tuple(float(v) for v in ci), radius=float(r),
                          lo=tuple(float(v) for v in lo), hi=tuple(float(v) for v in hi),
                          volume=volume, cube_volume=cube_volume, thickness=thickness)
            (kept if piece.thickness >= min_thickness else dropped).append(piece)
    return kept, dropped
