"""Targets of the IK, component-major: the tool point, and the commanded frame.

A point's target is a column of a (k, N) array: k = 3 rows, the tool-point
position [m], for a position task; k = 12 with orientation rows, the
position and the commanded frame n, C~ = R_cmd T^T (T the tool rotation),
column by column: row 3 + 3 i + c is component c of C~'s column i. Rotating
the command into frame n once per point lets the orientation rows compare
it with the chain's last frame directly (the pose error is the same: see
:mod:`~nurbscli.robot.ik.orientation`).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def pack(x: np.ndarray, rot: np.ndarray | None, tool_rot: np.ndarray) -> np.ndarray:
    """Targets (k, N) from positions x (N, 3) and tool rotations (N, 3, 3) or None."""
    xc = np.ascontiguousarray(x.T)
    if rot is None:
        return xc
    cmd = rot if np.array_equal(tool_rot, np.eye(3)) else rot @ tool_rot.T  # C~ = R T^T
    out = np.empty((12, x.shape[0]))
    out[:3] = xc
    out[3:] = cmd.transpose(2, 1, 0).reshape(9, -1)  # row 3 + 3 i + c = C~[c, i]
    return out


def frame_of(xc: np.ndarray) -> list:
    """The commanded frame's columns c~_1..3 of targets (12, N), 3-tuples of rows."""
    return [tuple(xc[3 + 3 * i + c] for c in range(3)) for i in range(3)]


def matrices(xc: np.ndarray) -> np.ndarray:
    """(N, 3, 3) commanded frames C~ of targets (12, N)."""
    return xc[3:].reshape(3, 3, -1).transpose(2, 1, 0)


def distance(xa: np.ndarray, xb: np.ndarray, scale: float) -> np.ndarray:
    """(N,) [m] between targets: the position distance, with orientation rows
    combined with the rotation angle as sqrt(|dx|^2 + (scale theta)^2), theta
    from the chord |dC~|_F = 2 sqrt(2) sin(theta / 2)."""
    d2 = np.sum((xa[:3] - xb[:3]) ** 2, axis=0)
    if xa.shape[0] > 3:
        d2 = d2 + (0.5 * scale * scale) * np.sum((xa[3:] - xb[3:]) ** 2, axis=0)
    return np.sqrt(d2)


def blend(x0: np.ndarray, x1: np.ndarray, frac) -> np.ndarray:
    """Targets a fraction of the way from x0 to x1 (k, C): positions on the
    straight line, frames by the shortest rotation (slerp).

    ``frac`` a float gives (k, C); (T,) gives (T, k, C)."""
    scalar = np.ndim(frac) == 0
    f = np.asarray(frac, dtype=float).reshape(-1)
    pos = x0[None, :3] + f[:, None, None] * (x1[:3] - x0[:3])[None, :, :]
    if x0.shape[0] == 3:
        return pos[0] if scalar else pos
    c = np.broadcast_shapes(x0.shape, x1.shape)[1]
    r0 = matrices(np.broadcast_to(x0, (12, c)))
    r1 = matrices(np.broadcast_to(x1, (12, c)))
    rel = Rotation.from_matrix(r1 @ r0.transpose(0, 2, 1)).as_rotvec()  # (C, 3)
    out = np.empty((f.size, 12, c))
    out[:, :3] = pos
    for t, ft in enumerate(f):
        rt = Rotation.from_rotvec(ft * rel).as_matrix() @ r0
        out[t, 3:] = rt.transpose(2, 1, 0).reshape(9, -1)
    return out[0] if scalar else out


def rotation_rates(s: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(3, M) [rad/m] the world angular velocity per unit arc length of the
    rotations rot (M, 3, 3) at s (M,): omega_s = vee(R_s R^T) = 1/2 sum_i
    r_i x (r_i)_s over the columns r_i, with R_s the node slopes of the C2
    spline through the matrix entries (O(h^4) like the positions' tangent;
    R_s R^T is skew to that order, the half-sum takes its skew part)."""
    from nurbscli.robot.ik.splines import slopes_cm

    m_pts = s.size
    if m_pts < 2:
        return np.zeros((3, m_pts))
    cols = np.ascontiguousarray(rot.transpose(2, 1, 0).reshape(9, m_pts))  # 3 i + c
    slope = slopes_cm(s, cols)
    omega = np.zeros((3, m_pts))
    for i in range(3):
        r = cols[3 * i : 3 * i + 3]
        d = slope[3 * i : 3 * i + 3]
        omega[0] += r[1] * d[2] - r[2] * d[1]
        omega[1] += r[2] * d[0] - r[0] * d[2]
        omega[2] += r[0] * d[1] - r[1] * d[0]
    omega *= 0.5
    return omega
