"""The grid between skeleton points: interpolated, polished by Newton, repaired.

The skeleton (every ``skeleton_step``) is solved by continuation; the grid
points between are interpolated from it and polished by Newton, block by
block so a block's guess is still in the caches for its polish and the
temporaries stay small. Points the polish cannot bring onto the optimum
near their guess are re-solved by continuation over their segment.
"""

from __future__ import annotations

import numpy as np

from nurbscli.robot.ik.continuation import track_path
from nurbscli.robot.ik.diagnose import unreachable_error
from nurbscli.robot.ik.jointpath import PathPoints
from nurbscli.robot.ik.newton import NewtonResult, block_slices, newton_blocks, newton_solve
from nurbscli.robot.ik.problem import Problem
from nurbscli.robot.ik.splines import hermite_cm, quintic_intervals, slopes_cm

# Interpolated guesses are clipped this far inside the limits (a share of the
# range): they are ~1e-10 off the optimum, which the barrier keeps farther in.
_GUESS_MARGIN = 1e-6


class Grid:
    """Results at every grid point, component-major.

    Attributes
    ----------
    q, q_s : (n, M) joints and dq/ds
    lam : (m, M) multipliers
    pos, opt, sig : (M,) position and optimality residuals, sigma_min
    rot : (M,) orientation residuals, or None (a position task)
    """

    __slots__ = ("q", "q_s", "lam", "pos", "opt", "sig", "rot")

    def __init__(self, n: int, m: int, m_pts: int):
        self.q = np.empty((n, m_pts))
        self.q_s = np.empty((n, m_pts))
        self.lam = np.empty((m, m_pts))
        self.pos = np.zeros(m_pts)
        self.opt = np.zeros(m_pts)
        self.sig = np.full(m_pts, np.inf)
        self.rot = None if m == 3 else np.zeros(m_pts)

    def put(self, idx, nw: NewtonResult) -> None:
        """Store the Newton result ``nw`` at ``idx``."""
        self.q[:, idx], self.q_s[:, idx], self.lam[:, idx] = nw.q, nw.q_s, nw.lam
        self.pos[idx], self.opt[idx], self.sig[idx] = nw.pos, nw.opt, nw.sigma
        if self.rot is not None:
            self.rot[idx] = nw.rot


class _Polisher:
    """Polishes blocks of grid points from their guesses into the grid and
    collects those that do not land on the optimum near the guess."""

    def __init__(self, pb: Problem, xc, tangent, grid: Grid):
        crit = pb.crit
        self.pb, self.xc, self.tangent, self.grid = pb, xc, tangent, grid
        self.lo = crit.lo[:, None] + _GUESS_MARGIN * crit.r[:, None]
        self.hi = crit.hi[:, None] - _GUESS_MARGIN * crit.r[:, None]
        self.bad: list = []
        self.iterations = 0

    def __call__(self, idx: np.ndarray, guess: np.ndarray) -> None:
        """Polish points ``idx`` from ``guess`` (n + m, len(idx)): q and lam."""
        pb, n = self.pb, self.grid.q.shape[0]
        gq = guess[:n]
        np.clip(gq, self.lo, self.hi, out=gq)
        nw = newton_solve(
            pb,
            gq,
            guess[n:],
            self.xc.take(idx, axis=1),
            want_sigma=True,
            tangent=self.tangent.take(idx, axis=1),
            min_steps=1,
        )
        self.grid.put(idx, nw)
        jump = np.abs(nw.q - gq)
        jump /= pb.crit.r[:, None]
        bad = ~nw.ok | (jump.max(axis=0) > pb.settings.polish_jump_tol)
        if bad.any():
            self.bad.append(idx[bad])
        self.iterations = max(self.iterations, int(np.max(nw.iters, initial=0)))


def polish_fine(pb: Problem, pts: PathPoints, tangent, skel, fine_idx, grid: Grid) -> tuple:
    """Interpolate the grid points ``fine_idx`` between the skeleton points
    (solved already, in ``grid``) and polish them by Newton.

    The guess is the quintic Hermite spline in q, q_s and q_ss (q_ss the
    slopes of the C2 spline through the skeleton's exact q_s), lam likewise
    from the slopes of its C2 spline; every point takes at least one Newton
    step, so it lands on the optimum to round-off, not merely within the
    targets (no tolerance-sized jitter between neighbours). tangent (3 or
    6, M): dx/ds (and omega_s).

    Returns
    -------
    bad : (B,) grid indices the polish did not bring onto the optimum near
        the guess (``polish_jump_tol``)
    iterations : int, the most Newton iterations of a point
    """
    s = pts.s
    polish = _Polisher(pb, pts.xt, tangent, grid)
    # q and lam stacked (n + m rows): values, slopes, second derivatives.
    s_sk = s[skel]
    y_sk = np.concatenate([grid.q[:, skel], grid.lam[:, skel]])
    m_sk = np.concatenate([grid.q_s[:, skel], slopes_cm(s_sk, grid.lam[:, skel])])
    c_sk = slopes_cm(s_sk, m_sk)
    spline = (s_sk, y_sk, m_sk, c_sk)
    k_uni = _polish_uniform(pb, s, skel, spline, polish)
    counts = np.diff(skel) - 1
    if k_uni < counts.size:  # the rest, with gathers
        interval = np.repeat(np.arange(skel.size - 1), np.diff(skel))  # of each grid point
        rest = fine_idx[fine_idx > skel[k_uni]]
        for sl in block_slices(rest.size, pb.settings.newton_block):
            idx = rest[sl]
            t = s.take(idx)
            polish(idx, hermite_cm(s_sk, y_sk, m_sk, t, cc=c_sk, i=interval.take(idx)))
    bad = np.concatenate(polish.bad) if polish.bad else np.zeros(0, dtype=np.int64)
    return bad, polish.iterations


def _polish_uniform(pb: Problem, s, skel, spline, polish: _Polisher) -> int:
    """Polish the skeleton intervals with the first interval's point count.

    The skeleton is uniform in grid index up to its last interval or so:
    there the points of a block form an (offsets, intervals) array and the
    guess needs no gathers. Returns the number of intervals done."""
    s_sk, y_sk, m_sk, c_sk = spline
    counts = np.diff(skel) - 1
    c = int(counts[0])
    k_uni = int(np.argmax(counts != c)) if np.any(counts != c) else counts.size
    if c == 0:
        k_uni = 0
    offsets = np.arange(1, c + 1)[:, None]
    per = max(1, pb.settings.newton_block // max(c, 1))
    for k0 in range(0, k_uni, per):
        idx2 = skel[k0 : min(k0 + per, k_uni)][None, :] + offsets
        guess = quintic_intervals(s_sk, y_sk, m_sk, c_sk, k0, s.take(idx2))
        polish(idx2.ravel(), guess.reshape(guess.shape[0], -1))
    return k_uni


def refine_segments(pb: Problem, pts: PathPoints, skel, tangent, grid: Grid, bad_idx) -> None:
    """Re-solve the skeleton segments holding bad fine points by sequential
    continuation over their grid points (vectorized across segments)."""
    seg = np.unique(np.searchsorted(skel, bad_idx, side="right") - 1)
    a, b = skel[seg], skel[seg + 1]
    length = int(np.max(b - a))
    steps = np.minimum(a[None, :] + np.arange(1, length + 1)[:, None], b[None, :])  # (T, G)
    xt = pts.xt
    qs, ls, fail, _ = track_path(
        pb, grid.q[:, a], grid.lam[:, a], xt[:, a], xt[:, steps].transpose(1, 0, 2)
    )
    if np.any(fail < length):
        g = int(np.argmin(np.where(fail < length, a, np.iinfo(np.int64).max)))
        t = int(fail[g])
        q_last = grid.q[:, a[g]] if t == 0 else qs[t - 1, :, g]
        raise unreachable_error(pb, pts, int(steps[t, g]), q_last)
    inner = steps < b[None, :]
    idx = steps[inner]
    grid.q[:, idx] = qs.transpose(1, 0, 2)[:, inner]
    grid.lam[:, idx] = ls.transpose(1, 0, 2)[:, inner]
    nw = newton_blocks(
        pb,
        grid.q[:, idx],
        grid.lam[:, idx],
        xt[:, idx],
        want_sigma=True,
        max_iter=2,
        tangent=tangent[:, idx],
    )
    grid.q[:, idx], grid.pos[idx], grid.opt[idx], grid.sig[idx], grid.q_s[:, idx] = (
        nw.q,
        nw.pos,
        nw.opt,
        nw.sigma,
        nw.q_s,
    )
    if grid.rot is not None:
        grid.rot[idx] = nw.rot
