"""One hypothesis property per limit kind of a jerk-limited run: 0 violations on the 2 ms samples.

Paths: smooth random taught paths from np.random.default_rng(<literal>),
picked by index; hypothesis draws the limits. Each property checks its own
limit with the contract's measure, the finite differences of the samples, at
the 1 % slack (the chord tolerance by the true chord error, brute force). The
joint limits come from a linear joint map q = W p (rad per metre of tool
motion) as a PathLimit of the planner: the same interface as the robot's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interp_helpers import SLACK, true_chord_errors

from nurbscli.curve import fit_waypoints
from nurbscli.plan import (
    JerkBounds,
    Limits,
    LinearBounds,
    PathConstraints,
    SpeedLimit,
    Violations,
    interpolate_lookahead,
    param_derivatives,
)
from nurbscli.robot.ik import spline_slopes

PROPERTY = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
vmax_s = st.floats(0.1, 0.6)
amax_s = st.floats(1.0, 10.0)
jmax_s = st.floats(30.0, 600.0)
T = 2e-3


def wavy_paths(rng: np.random.Generator, count: int, points: int = 5) -> list:
    """``count`` smooth taught paths of ``points`` points, steps 4-10 cm, turns <= 60 deg."""
    out = []
    for _ in range(count):
        pts = [np.zeros(3)]
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        for _ in range(points - 1):
            direction = direction + rng.normal(size=3) * 0.6
            direction /= np.linalg.norm(direction)
            pts.append(pts[-1] + rng.uniform(0.04, 0.10) * direction)
        out.append(fit_waypoints(np.array(pts)).curve)
    return out


def _limits(vmax, amax, jmax):
    return Limits(period=T, tol=2e-6, vmax=vmax, amax=amax, jmax=jmax)


def _run(seed: int, index: int, limits: Limits, sources=()):
    curve = wavy_paths(np.random.default_rng(seed), 6)[index]
    return curve, interpolate_lookahead(curve, limits, sources=sources).setpoints


@PROPERTY
@given(index=st.integers(0, 5), vmax=vmax_s, amax=amax_s, jmax=jmax_s)
def test_vmax_holds_on_samples(index, vmax, amax, jmax):
    _, sp = _run(41, index, _limits(vmax, amax, jmax))
    v = np.linalg.norm(np.diff(sp.xyz, axis=0), axis=1) / T
    assert np.count_nonzero(v > SLACK * vmax) == 0, v.max() / vmax


@PROPERTY
@given(index=st.integers(0, 5), vmax=vmax_s, amax=amax_s, jmax=jmax_s)
def test_amax_holds_on_samples(index, vmax, amax, jmax):
    _, sp = _run(42, index, _limits(vmax, amax, jmax))
    acc = np.linalg.norm(np.diff(sp.xyz, 2, axis=0), axis=1) / T**2
    assert np.count_nonzero(acc > SLACK * amax) == 0, acc.max() / amax
    assert sp.feed[0] == 0.0 and abs(sp.feed[-1]) < 1e-9


@PROPERTY
@given(index=st.integers(0, 5), vmax=vmax_s, amax=amax_s, jmax=jmax_s)
def test_jmax_holds_on_samples(index, vmax, amax, jmax):
    _, sp = _run(43, index, _limits(vmax, amax, jmax))
    jerk = np.abs(np.diff(sp.s, 3)) / T**3
    assert np.count_nonzero(jerk > SLACK * jmax) == 0, jerk.max() / jmax
    assert abs(sp.accel[0]) < 1e-9 and abs(sp.accel[-1]) < 1e-9


@PROPERTY
@given(index=st.integers(0, 5), tol=st.floats(1e-6, 20e-6), jmax=jmax_s)
def test_chord_tol_holds_on_samples(index, tol, jmax):
    limits = Limits(period=T, tol=tol, vmax=0.5, amax=5.0, jmax=jmax)
    curve, sp = _run(45, index, limits)
    err = true_chord_errors(curve, sp.u)
    assert np.count_nonzero(err > tol * (1 + 1e-9) + 1e-15) == 0, err.max() / tol


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearJoints:
    """q = W p with per-joint vmax, amax, jmax: a PathLimit of the planner."""

    w: np.ndarray
    vmax: np.ndarray
    amax: np.ndarray
    jmax: np.ndarray

    def on_grid(self, grid) -> PathConstraints:
        u_s, u_ss = param_derivatives(grid.d1, grid.d2)
        c_s = grid.d1 * u_s[:, None]
        c_ss = grid.d2 * (u_s**2)[:, None] + grid.d1 * u_ss[:, None]
        q_s, q_ss = c_s @ self.w.T, c_ss @ self.w.T
        with np.errstate(divide="ignore"):
            speed = np.min(self.vmax / np.abs(q_s), axis=1)
        acc = LinearBounds(
            a=np.hstack([q_s, -q_s]),
            b=np.hstack([q_ss, -q_ss]),
            c=np.concatenate([self.amax, self.amax])[None, :],
            name="joint_amax",
        )
        jerk = JerkBounds(k=q_s, a=3.0 * q_ss, x=spline_slopes(grid.s, q_ss), c=self.jmax[None, :])
        return PathConstraints(
            speeds=(SpeedLimit(name="joint_vmax", limit=speed),), bounds=(acc,), jerks=(jerk,)
        )

    def check(self, sp) -> Violations:
        q = sp.xyz @ self.w.T
        factor = np.ones(len(q))
        for order, lim, root in ((1, self.vmax, 1.0), (2, self.amax, 2.0), (3, self.jmax, 3.0)):
            d = np.abs(np.diff(q, order, axis=0)) / T**order
            ratio = np.min(lim / np.maximum(d, 1e-300), axis=1)
            f = np.where(ratio * 1.005 < 1.0, ratio ** (1.0 / root), 1.0)
            for back in range(order + 1):  # every setpoint the difference touches
                seg = factor[order - back : len(q) - back]
                seg[:] = np.minimum(seg, f)
        bad = np.flatnonzero(factor < 1.0)
        return Violations(index=np.maximum(bad, 1), factor=factor[bad])


def _joint_run(kind: str, index: int, share: float):
    rng = np.random.default_rng(44)
    curve = wavy_paths(rng, 6)[index]
    w = rng.normal(size=(3, 3)) * 3.0
    gain = np.linalg.norm(w, axis=1)  # |dq/ds| at most
    limits = _limits(0.5, 5.0, 200.0)
    # the drawn kind below what the Cartesian limits alone would give: it binds
    lim = {"vmax": 0.5 * gain * 10, "amax": 5.0 * gain * 10, "jmax": 200.0 * gain * 10}
    lim[kind] = share * {"vmax": 0.5, "amax": 5.0, "jmax": 200.0}[kind] * gain
    joints = LinearJoints(w=w, **lim)
    sp = interpolate_lookahead(curve, limits, sources=(joints,)).setpoints
    order = {"vmax": 1, "amax": 2, "jmax": 3}[kind]
    d = np.abs(np.diff(sp.xyz @ w.T, order, axis=0)) / T**order
    return d / lim[kind][None, :]


@PROPERTY
@given(index=st.integers(0, 5), share=st.floats(0.2, 0.9))
def test_joint_vmax_holds_on_samples(index, share):
    over = _joint_run("vmax", index, share)
    assert np.count_nonzero(over > SLACK) == 0, over.max()


@PROPERTY
@given(index=st.integers(0, 5), share=st.floats(0.2, 0.9))
def test_joint_amax_holds_on_samples(index, share):
    over = _joint_run("amax", index, share)
    assert np.count_nonzero(over > SLACK) == 0, over.max()


@PROPERTY
@given(index=st.integers(0, 5), share=st.floats(0.2, 0.9))
def test_joint_jmax_holds_on_samples(index, share):
    over = _joint_run("jmax", index, share)
    assert np.count_nonzero(over > SLACK) == 0, over.max()
