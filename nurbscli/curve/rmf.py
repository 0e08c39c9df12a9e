"""The rotation-minimizing frame of a path by double reflection (Wang, Juettler, Zheng
and Liu, ACM TOG 27(1), 2008), vectorized.

Each step of the method maps the reference vector r_i to r_{i+1} by two
reflections, a linear map A_i = H(v2) H(v1) (a rotation): v1 = x_{i+1} - x_i
reflects (r_i, t_i) to (r_L, t_L), v2 = t_{i+1} - t_L takes t_L onto t_{i+1}.
The chain r_i = A_{i-1} ... A_0 r_0 is an ordered product, computed by a
parallel prefix scan (ceil(log2 M) batched 3x3 products) instead of a loop
over the nodes. Each r_i is then made exactly perpendicular to t_i (its
component along t_i, round-off of the products, removed).
"""

from __future__ import annotations

import numpy as np


def _reflector(v: np.ndarray) -> np.ndarray:
    """(M, 3, 3) Householder reflections I - 2 v v^T / v.v (the identity where v vanishes)."""
    vv = np.einsum("ij,ij->i", v, v)
    scale = np.divide(2.0, vv, out=np.zeros_like(vv), where=vv > 1e-300)
    return np.eye(3)[None] - scale[:, None, None] * v[:, :, None] * v[:, None, :]


def step_maps(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(M-1, 3, 3) the double-reflection maps A_i of nodes x (M, 3) with unit tangents t (M, 3)."""
    h1 = _reflector(np.diff(x, axis=0))
    t_l = np.einsum("kij,kj->ki", h1, t[:-1])
    h2 = _reflector(t[1:] - t_l)
    return h2 @ h1


def prefix_products(a: np.ndarray) -> np.ndarray:
    """(M, 3, 3) P_0 = I, P_{i+1} = A_i P_i for maps a (M-1, 3, 3), by a Hillis-Steele scan."""
    p = np.concatenate([np.eye(3)[None], a])  # p[i] = A_{i-1} for now
    step = 1
    while step < len(p):
        p[step:] = p[step:] @ p[:-step]
        step *= 2
    return p


def perpendicular(t0: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """A unit vector perpendicular to the unit t0 (3,): ``hint``'s part across t0
    when it has one, else the coordinate axis least along t0's."""
    candidates = [] if hint is None else [np.asarray(hint, dtype=float)]
    candidates += list(np.eye(3)[np.argsort(np.abs(t0))])
    for c in candidates:
        r = c - np.dot(c, t0) * t0
        n = np.linalg.norm(r)
        if n > 1e-6:
            return r / n
    raise ValueError("no perpendicular")  # unreachable for a unit t0


def rotation_minimizing(x: np.ndarray, t: np.ndarray, r0: np.ndarray) -> np.ndarray:
    """(M, 3) the reference vectors r_i of the RMF at nodes x (M, 3) with unit
    tangents t (M, 3), starting from r0 (3,) perpendicular to t[0]; each unit
    and perpendicular to its t_i."""
    r = prefix_products(step_maps(x, t)) @ np.asarray(r0, dtype=float)
    r = r - np.einsum("ij,ij->i", r, t)[:, None] * t
    return r / np.linalg.norm(r, axis=1)[:, None]


def minimal_turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) the smallest rotation taking the unit vector a onto the unit b
    (about a x b; the half turn about a perpendicular when b = -a)."""
    c = float(np.dot(a, b))
    axis = np.cross(a, b)
    s = float(np.linalg.norm(axis))
    if s < 1e-15:
        if c > 0:
            return np.eye(3)
        k = perpendicular(a)
        return 2.0 * np.outer(k, k) - np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * (kx @ kx)
