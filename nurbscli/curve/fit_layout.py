"""The fit's layout: which points are fitted, their parameters, and the pieces.

The *fit sequence* is the kept waypoints in order, with each blended corner P
replaced by the triple (A, P, B) (the blend's ends and the corner) and, for
an approximating fit, the points inside a blend's zone left out. Parameters
come from the sequence by the chosen parametrization, so every piece's
parameter sub-interval is its share of it, and with no blends the
parameters are exactly the plain fit's. The sequence is cut into pieces at the
program's ends, at stops and at every blend end:

* FIT pieces (three or more points) are fitted by the plain fit's rules: natural
  ends at stops, the program's own end condition at its ends, and G2 ends
  (tangent along the taught segment, zero curvature) where they meet a blend;
* LINE pieces (two points) are the straight line as a cubic;
* BLEND pieces (A, P, B) are the corner transitions of :mod:`nurbscli.curve.corner_blend`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nurbscli.curve.corner_blend import (
    BLEND_MAX_TURN,
    BLEND_SEGMENT_SHARE,
    JOIN_GAP,
    CornerBlends,
    design_blends,
)
from nurbscli.curve.program_preprocess import BLEND, SMOOTH, STOP, Classified, MergedProgram
from nurbscli.curve.taught_program import MERGE_ABSOLUTE
from nurbscli.curve.waypoint_parameters import (
    bessel_end_tangents,
    check_tangent_options,
    unit_direction,
    waypoint_params,
)
from nurbscli.errors import InputError, WaypointError
from nurbscli.modes import EndCondition, Parametrization

WAYPOINT, CORNER, ZONE_START, ZONE_END = 0, 1, 2, 3
"""Roles of the fit sequence's entries."""

FIT, LINE, BLEND_PIECE = 0, 1, 2
"""Kinds of pieces."""

NATURAL_END, TANGENT_END, G2_END = 0, 1, 2
"""End conditions of a FIT piece: C'' = 0; C' given; C' given and C'' = 0."""


@dataclass(frozen=True, kw_only=True, eq=False)
class Layout:
    """The fit sequence and its pieces.

    Attributes
    ----------
    points : (S, 3) array [m]
        Fit sequence: waypoints, blend ends A and B, corners P.
    u : (S,) array
        Their parameters on [0, 1].
    role : (S,) int8 array
        WAYPOINT, CORNER, ZONE_START (A) or ZONE_END (B).
    owner : (S,) int array
        Kept index of the waypoint each entry stands for (the corner's for A, P, B).
    starts_blend : (S,) bool array
        A ZONE_END that is also the next blend's start (two blends sharing a point).
    first, last : (P,) int arrays
        Sequence indices of each piece's ends.
    kind : (P,) int8 array
        FIT, LINE or BLEND_PIECE.
    start, end : (P,) int8 arrays
        End conditions of FIT pieces.
    start_vec, end_vec : (P, 3) arrays [m per unit u]
        C' imposed at TANGENT_END and G2 ends.
    blends : CornerBlends
        One per blended corner, in order.
    blend_owner : (J,) int array
        Kept index of each blended corner.
    dropped : (k,) bool array
        Kept waypoints left out as lying in a blend's zone (approximating fit).
    zone_owner : (k,) int array
        Kept index of the corner whose zone each dropped point lies in, else -1.
    """

    points: np.ndarray
    u: np.ndarray
    role: np.ndarray
    owner: np.ndarray
    starts_blend: np.ndarray
    first: np.ndarray
    last: np.ndarray
    kind: np.ndarray
    start: np.ndarray
    end: np.ndarray
    start_vec: np.ndarray
    end_vec: np.ndarray
    blends: CornerBlends
    blend_owner: np.ndarray
    dropped: np.ndarray
    zone_owner: np.ndarray


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def corner_blends(q: np.ndarray, numbers: np.ndarray, cls: Classified):
    """Blends of the BLEND points, on the (simplified) polyline's segments.

    Returns
    -------
    owner : (J,) int array
        Kept indices of the corners.
    blends : CornerBlends
    d_in, d_out : (J, 3) arrays
        Unit directions of the segments the blends are tangent to.
    """
    owner = np.flatnonzero(cls.kind == BLEND)
    pos = np.searchsorted(cls.vertices, owner)
    before, after = cls.vertices[pos - 1], cls.vertices[pos + 1]
    seg_in = q[owner] - q[before]
    seg_out = q[after] - q[owner]
    too_sharp = np.flatnonzero(cls.turn[owner] > BLEND_MAX_TURN)
    if too_sharp.size:
        i = owner[too_sharp[0]]
        raise WaypointError(
            f"the path turns back by {np.degrees(cls.turn[i]):.2f} deg, too sharp to blend",
            expected=f"a turn below {np.degrees(BLEND_MAX_TURN):.2f} deg, or a stop (stop: true)",
            waypoint=int(numbers[i]),
            attribute="blend",
        )
    room = BLEND_SEGMENT_SHARE * np.minimum(
        np.linalg.norm(seg_in, axis=1), np.linalg.norm(seg_out, axis=1)
    )
    d_in, d_out = _unit(seg_in), _unit(seg_out)
    blends = design_blends(q[owner], d_in, d_out, cls.tolerance[owner], room)
    return owner, blends, d_in, d_out


def zone_points(q: np.ndarray, vertices: np.ndarray, zone: np.ndarray) -> np.ndarray:
    """The blend whose zone each kept point lies in, (k,) int: the corner's
    kept index, -1 for points in no zone.

    Only points the Douglas-Peucker polyline dropped can lie in one: each is
    measured along its simplified segment from either end, and is in the zone
    of that end's blend when closer than the zone length a (``zone``, (k,),
    0 where the vertex is no blend).
    """
    owner = np.full(len(q), -1)
    off = np.setdiff1d(np.arange(len(q)), vertices, assume_unique=True)
    if off.size == 0:
        return owner
    v = np.searchsorted(vertices, off) - 1
    vs, ve = vertices[v], vertices[v + 1]
    e = _unit(q[ve] - q[vs])
    from_end = np.einsum("ij,ij->i", q[ve] - q[off], e)
    from_start = np.einsum("ij,ij->i", q[off] - q[vs], e)
    near_end = (zone[ve] > 0) & (from_end < zone[ve] + MERGE_ABSOLUTE)
    near_start = (zone[vs] > 0) & (from_start < zone[vs] + MERGE_ABSOLUTE)
    owner[off] = np.where(near_end, ve, np.where(near_start, vs, -1))
    return owner


def fit_sequence(q: np.ndarray, kind: np.ndarray, owner_b: np.ndarray, cps: np.ndarray, dropped):
    """The fit sequence's points, roles and owners (see the module's docstring).

    Returns
    -------
    points : (S, 3) array, role : (S,) int8, owner : (S,) int
    """
    counts = np.where(dropped, 0, np.where(kind == BLEND, 3, 1))
    owner = np.repeat(np.arange(len(q)), counts)
    pos = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    points = q[owner].copy()
    is_blend = kind[owner] == BLEND
    role = np.where(
        is_blend, np.array([ZONE_START, CORNER, ZONE_END])[np.minimum(pos, 2)], WAYPOINT
    )
    blend_no = np.full(len(q), -1)
    blend_no[owner_b] = np.arange(len(owner_b))
    j = blend_no[owner]
    a_at, b_at = np.flatnonzero(role == ZONE_START), np.flatnonzero(role == ZONE_END)
    points[a_at] = cps[j[a_at], 0]
    points[b_at] = cps[j[b_at], -1]
    return points, role.astype(np.int8), owner


def share_joins(points, role, owner, q):
    """Let two blends that meet on their common segment share one point.

    Where a blend's end B and the next blend's start A leave less than
    JOIN_GAP of the segment between them (both zones took half of it), A is
    dropped and B starts the next blend: no zero-length piece.

    Returns
    -------
    keep : (S,) bool array
        Entries that stay.
    starts_blend : (S,) bool array
        B entries that also start the next blend.
    """
    s = np.flatnonzero((role[:-1] == ZONE_END) & (role[1:] == ZONE_START))
    gap = np.linalg.norm(points[s + 1] - points[s], axis=1)
    seg = np.linalg.norm(q[owner[s + 1]] - q[owner[s]], axis=1)
    join = s[gap <= JOIN_GAP * seg]
    keep = np.ones(len(points), dtype=bool)
    keep[join + 1] = False
    starts_blend = np.zeros(len(points), dtype=bool)
    starts_blend[join] = True
    return keep, starts_blend


def cut_pieces(role, owner, starts_blend, kind_kept):
    """Pieces of the sequence: (first, last, kind), each (P,)."""
    n = len(role)
    is_break = (
        (role == ZONE_START)
        | (role == ZONE_END)
        | ((role == WAYPOINT) & (kind_kept[owner] == STOP))
    )
    is_break[[0, -1]] = True
    br = np.flatnonzero(is_break)
    first, last = br[:-1], br[1:]
    blend = (role[first] == ZONE_START) | starts_blend[first]
    kind = np.where(blend, BLEND_PIECE, np.where(last - first == 1, LINE, FIT)).astype(np.int8)
    assert np.all(role[first[blend] + 1] == CORNER) and np.all(last[blend] - first[blend] == 2)
    assert last[-1] == n - 1
    return first, last, kind


def program_tangents(points, u, first, last, kind, end: EndCondition, start_tangent, end_tangent):
    """Unit C' directions at the program's two ends (``end`` tangent): the
    given ones, or Bessel estimates from the first / last piece; (None, None)
    for natural ends."""
    check_tangent_options(end, start_tangent, end_tangent)
    if end is not EndCondition.TANGENT:
        return None, None
    for given, piece, name in (
        (start_tangent, 0, "start_tangent"),
        (end_tangent, -1, "end_tangent"),
    ):
        if given is not None and kind[piece] != FIT:
            raise InputError(
                f"{{{name}}} given for a piece of two waypoints, whose fit is the straight line between them",
                expected=f"at least 3 waypoints in the piece for {{{name}}}",
                fields=name,
            )
    s0, s1 = slice(first[0], last[0] + 1), slice(first[-1], last[-1] + 1)
    est0, _ = bessel_end_tangents(points[s0], u[s0])
    _, est1 = bessel_end_tangents(points[s1], u[s1])
    t0 = unit_direction(est0 if start_tangent is None else start_tangent, "start_tangent")
    t1 = unit_direction(est1 if end_tangent is None else end_tangent, "end_tangent")
    return t0, t1


def end_conditions(points, u, role, owner, first, last, kind, blend_no, d_in, d_out, tangents):
    """(start, end, start_vec, end_vec) of the pieces (see :class:`Layout`).

    Speeds follow the interpolating fit's rule: |C'| is the piece's chord
    length over its parameter width (the total chord length for one piece on
    [0, 1]); at the program's tangent ends it is summed as ``ndarray.sum``
    does, so that a program of one piece is bitwise the plain fit.
    """
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    speed = np.add.reduceat(chords, first) / (u[last] - u[first])
    fit = kind == FIT
    g2_start = fit & (role[first] == ZONE_END)
    g2_end = fit & (role[last] == ZONE_START)
    start = np.where(g2_start, G2_END, NATURAL_END).astype(np.int8)
    end = np.where(g2_end, G2_END, NATURAL_END).astype(np.int8)
    start_vec = np.zeros((len(first), 3))
    end_vec = np.zeros((len(first), 3))
    start_vec[g2_start] = d_out[blend_no[owner[first[g2_start]]]]
    end_vec[g2_end] = d_in[blend_no[owner[last[g2_end]]]]
    start_vec *= speed[:, None]
    end_vec *= speed[:, None]
    t0, t1 = tangents
    if t0 is not None:
        for p, t, cond, vec in ((0, t0, start, start_vec), (len(first) - 1, t1, end, end_vec)):
            if fit[p]:
                cond[p] = TANGENT_END
                vec[p] = t * (chords[first[p] : last[p]].sum() / (u[last[p]] - u[first[p]]))
    return start, end, start_vec, end_vec


def build_layout(
    merged: MergedProgram,
    cls: Classified,
    *,
    param: Parametrization,
    end: EndCondition,
    start_tangent=None,
    end_tangent=None,
) -> Layout:
    """The fit sequence, its parameters and its pieces for a classified program."""
    q = merged.points
    owner_b, blends, d_in, d_out = corner_blends(q, merged.numbers, cls)
    zone = np.zeros(len(q))
    zone[owner_b] = blends.zone
    zone_owner = zone_points(q, cls.vertices, zone)
    dropped = zone_owner >= 0
    points, role, owner = fit_sequence(q, cls.kind, owner_b, blends.control_points, dropped)
    keep, starts_blend = share_joins(points, role, owner, q)
    points, role, owner, starts_blend = points[keep], role[keep], owner[keep], starts_blend[keep]
    blend_no = np.full(len(q), -1)
    blend_no[owner_b] = np.arange(len(owner_b))
    shared = np.flatnonzero(starts_blend)
    if shared.size:  # the next blend starts exactly at the shared point
        cps = blends.control_points.copy()
        cps[blend_no[owner[shared + 1]], 0] = points[shared]
        blends = CornerBlends(**{**vars(blends), "control_points": cps})
    u = waypoint_params(points, param)
    first, last, kind = cut_pieces(role, owner, starts_blend, cls.kind)
    tangents = program_tangents(points, u, first, last, kind, end, start_tangent, end_tangent)
    start, end_c, start_vec, end_vec = end_conditions(
        points, u, role, owner, first, last, kind, blend_no, d_in, d_out, tangents
    )
    return Layout(
        points=points,
        u=u,
        role=role,
        owner=owner,
        starts_blend=starts_blend,
        first=first,
        last=last,
        kind=kind,
        start=start,
        end=end_c,
        start_vec=start_vec,
        end_vec=end_vec,
        blends=blends,
        blend_owner=owner_b,
        dropped=dropped,
        zone_owner=zone_owner,
    )


def smooth_program(q: np.ndarray) -> tuple[MergedProgram, Classified]:
    """The preprocessing result of a program of smooth points, nothing merged:
    the layout of a plain interpolating fit (one piece)."""
    m = len(q)
    nan = np.full(m, np.nan)
    merged = MergedProgram(
        points=q,
        numbers=np.arange(1, m + 1),
        group=np.arange(m),
        stop=nan,
        blend=nan,
        dwell=nan,
        feed=nan,
        merged=(),
    )
    kind = np.full(m, SMOOTH, dtype=np.int8)
    kind[[0, -1]] = STOP
    cls = Classified(
        kind=kind,
        reason=np.zeros(m, dtype=np.int8),
        tolerance=nan,
        turn=np.zeros(m),
        vertices=np.arange(m),
        reversals=(),
    )
    return merged, cls
