"""Douglas-Peucker simplification of a polyline, level by level.

Spec section 1: with ``--fit-tol`` the polyline is simplified to ``fit_tol``
for the corner and reversal tests only (the fit itself sees every point).
Instead of recursing segment by segment, each round takes every segment not
yet within tolerance at once: the distances of their interior points to
their chords in a few array operations, the farthest point of each by a
segmented maximum, and the splits. The result is exactly the textbook
recursion's.

A round costs O(points in open segments), and DP needs ~log2(n) rounds on
balanced splits (more on noisy paths). Long segments skip most of their
points exactly: with each block of BLOCK consecutive points summarized by
its centroid c and radius r, every point's distance lies within r of the
centroid's (distance to a set is 1-Lipschitz), so a block whose bound
d(c) + r falls below another block's d(c') - r' cannot hold the farthest
point and is never evaluated point by point.
"""

from __future__ import annotations

import numpy as np

BLOCK = 64
"""Points per block of the long-segment bound: small enough that a block's
radius is a few point spacings, large enough that the centroids are 1/64 of
the points."""

LONG = 16 * BLOCK
"""Segments with more interior points than this use the block bound; below,
evaluating every point is as cheap as bounding."""


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point to the segment [a, b], (N,) [m].

    Parameters
    ----------
    points, a, b : (N, 3) arrays [m]
        Points and their segments' ends (a segment of zero length is its point).

    Notes
    -----
    The distance to the *segment*, not its line: a point beyond an end counts
    by its distance to that end, so a path that runs back along itself (a
    reversal) is never simplified away.
    """
    ab = b - a
    ap = points - a
    len2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(np.einsum("ij,ij->i", ap, ab) / len2, 0.0, 1.0)
    t = np.where(len2 > 0, t, 0.0)
    off = ap - t[:, None] * ab
    return np.sqrt(np.einsum("ij,ij->i", off, off))


def _squared_distances(xyz, idx, counts, a, ab) -> np.ndarray:
    """|P - segment|^2 of points ``idx`` (grouped by segment, ``counts`` each)
    from segments a + t ab, t in [0, 1]; component arrays and run-length
    repeats, the cheapest gathers numpy has."""
    len2 = np.einsum("ij,ij->i", ab, ab)
    inv = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0)
    ap = [np.take(c, idx) - np.repeat(a[:, k], counts) for k, c in enumerate(xyz)]
    g = [np.repeat(ab[:, k], counts) for k in range(3)]
    dot = ap[0] * g[0] + ap[1] * g[1] + ap[2] * g[2]
    t = dot * np.repeat(inv, counts)
    np.clip(t, 0.0, 1.0, out=t)
    ap2 = ap[0] * ap[0] + ap[1] * ap[1] + ap[2] * ap[2]
    return ap2 - t * (2.0 * dot - t * np.repeat(len2, counts))  # |ap - t ab|^2


def _expand(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Concatenated ranges [starts_i, starts_i + lengths_i), (sum(lengths),)."""
    offsets = np.cumsum(lengths) - lengths
    return np.arange(int(lengths.sum())) + np.repeat(starts - offsets, lengths)


def _blocks(q: np.ndarray):
    """Centroids (nb, 3) and radii (nb,) of the full blocks of BLOCK points."""
    nb = len(q) // BLOCK
    pts = q[: nb * BLOCK].reshape(nb, BLOCK, 3)
    centre = pts.mean(axis=1)
    radius = np.sqrt(np.max(np.sum((pts - centre[:, None]) ** 2, axis=2), axis=1))
    return centre, radius


def _candidate_ranges(xyz, blocks, starts, ends, a, ab):
    """Ranges of interior points to evaluate per segment: all of a short one;
    a long one's partial head and tail blocks and the full blocks whose bound
    d(c) + r reaches the best lower bound max d(c') - r'.

    Returns
    -------
    seg, r0, rlen : (R,) arrays
        Each range's segment, first point, length, sorted by segment then start.
    """
    centre, radius = blocks
    long_ = np.flatnonzero(ends - starts - 1 > LONG) if len(radius) else np.empty(0, int)
    short = np.setdiff1d(np.arange(len(starts)), long_, assume_unique=True)
    seg = [short]
    r0 = [starts[short] + 1]
    rlen = [ends[short] - starts[short] - 1]
    if long_.size:
        b0 = -(-(starts[long_] + 1) // BLOCK)  # first full block
        b1 = ends[long_] // BLOCK  # one past the last full block
        nblk = b1 - b0
        blk = _expand(b0, nblk)
        owner = np.repeat(long_, nblk)
        cxyz = [np.ascontiguousarray(centre[:, k]) for k in range(3)]
        d = np.sqrt(np.maximum(_squared_distances(cxyz, blk, nblk, a[long_], ab[long_]), 0.0))
        first = np.cumsum(nblk) - nblk
        lower = np.maximum.reduceat(d - radius[blk], first)
        keep = d + radius[blk] >= np.repeat(lower, nblk)
        seg += [long_, owner[keep], long_]
        r0 += [starts[long_] + 1, blk[keep] * BLOCK, b1 * BLOCK]
        rlen += [
            b0 * BLOCK - starts[long_] - 1,
            np.full(int(keep.sum()), BLOCK),
            ends[long_] - b1 * BLOCK,
        ]
    seg, r0, rlen = (np.concatenate(x) for x in (seg, r0, rlen))
    order = np.lexsort((r0, seg))
    return seg[order], r0[order], rlen[order]


def douglas_peucker(points, tol: float, keep=None) -> np.ndarray:
    """Indices of the vertices of the simplified polyline, sorted, (V,) int.

    Parameters
    ----------
    points : (n, 3) array [m]
        The polyline, n >= 2.
    tol : float [m]
        Every dropped point lies within ``tol`` of the simplified polyline's
        segment that spans it.
    keep : (n,) bool array, optional
        Points that must stay vertices (the ends always do): explicit stops,
        blends, dwells.

    Returns
    -------
    (V,) int array
        Vertex indices into ``points``, increasing, first 0 and last n-1.
    """
    q = np.asarray(points, dtype=float)
    xyz = [np.ascontiguousarray(q[:, k]) for k in range(3)]
    blocks = _blocks(q)
    vertex = np.zeros(len(q), dtype=bool)
    vertex[[0, -1]] = True
    if keep is not None:
        vertex |= np.asarray(keep, dtype=bool)
    fixed = np.flatnonzero(vertex)
    starts, ends = fixed[:-1], fixed[1:]
    while True:
        open_ = ends - starts > 1
        starts, ends = starts[open_], ends[open_]
        if starts.size == 0:
            break
        a = q[starts]
        ab = q[ends] - a
        seg, r0, rlen = _candidate_ranges(xyz, blocks, starts, ends, a, ab)
        counts = np.bincount(seg, weights=rlen, minlength=len(starts)).astype(int)
        idx = _expand(r0, rlen)
        d2 = _squared_distances(xyz, idx, counts, a, ab)
        first = np.cumsum(counts) - counts
        worst = np.maximum.reduceat(d2, first)
        split = worst > tol * tol
        # the farthest point of each splitting segment (the first one on ties)
        hit = np.flatnonzero(d2 == np.repeat(np.where(split, worst, np.inf), counts))
        _, pick = np.unique(np.searchsorted(first, hit, side="right") - 1, return_index=True)
        at = idx[hit[pick]]
        vertex[at] = True
        starts = np.concatenate([starts[split], at])
        ends = np.concatenate([at, ends[split]])
    return np.flatnonzero(vertex)


def merge_close_vertices(points, vertices: np.ndarray, min_length: float, keep=None) -> np.ndarray:
    """Thin runs of simplified-polyline vertices closer together than ``min_length``.

    Douglas-Peucker often keeps a point and its neighbour (both far from a
    chord); the direction of the tiny segment between them is noise, and so
    would be the turn angles at both. Each run of vertices joined by segments
    shorter than ``min_length`` keeps its forced vertices (``keep``, the ends)
    or, having none, the one farthest from the segment between the run's
    outer neighbours (DP's own choice).

    Returns
    -------
    (V',) int array
        The remaining vertices, sorted.
    """
    q = np.asarray(points, dtype=float)
    forced = np.zeros(len(q), dtype=bool)
    forced[[0, -1]] = True
    if keep is not None:
        forced |= np.asarray(keep, dtype=bool)
    gaps = np.linalg.norm(np.diff(q[vertices], axis=0), axis=1)
    run = np.concatenate([[0], np.cumsum(gaps >= min_length)])
    starts = np.flatnonzero(np.diff(run, prepend=-1))
    size = np.diff(np.append(starts, len(vertices)))
    has_forced = np.maximum.reduceat(forced[vertices].astype(int), starts) > 0
    stay = forced[vertices] | np.repeat(size == 1, size)
    free = np.flatnonzero(~has_forced & (size > 1))  # runs that keep their farthest vertex
    if free.size:
        lo, hi = starts[free], starts[free] + size[free] - 1
        members = _expand(lo, size[free])
        a = q[vertices[np.maximum(lo - 1, 0)]]
        b = q[vertices[np.minimum(hi + 1, len(vertices) - 1)]]
        d = segment_distances(
            q[vertices[members]], np.repeat(a, size[free], 0), np.repeat(b, size[free], 0)
        )
        best = np.maximum.reduceat(d, np.cumsum(size[free]) - size[free])
        hit = np.flatnonzero(d == np.repeat(best, size[free]))
        owner = np.searchsorted(np.cumsum(size[free]) - size[free], hit, side="right") - 1
        _, pick = np.unique(owner, return_index=True)
        stay[members[hit[pick]]] = True
    return vertices[stay]
