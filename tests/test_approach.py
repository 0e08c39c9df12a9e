"""The approach move (plan.plan_approach): a synchronized, time-optimal, jerk-limited
joint-space line from rest to rest, checked against an independent brute force."""

from __future__ import annotations

import numpy as np
import pytest
from approach_helpers import brute_force_rest_to_rest, synchronized_optimum

from nurbscli.errors import InputError
from nurbscli.plan import double_s, plan_approach

T = 0.002


@pytest.mark.parametrize(
    "h, vmax, amax, jmax",
    [
        (1.0, 1.0, 2.0, 10.0),  # cruise, amax reached
        (0.05, 1.0, 2.0, 10.0),  # no cruise, amax reached
        (0.002, 1.0, 2.0, 10.0),  # jerk phases only
        (1.0, 0.5, 5.0, 10.0),  # cruise, amax not reached (vmax * jmax < amax^2)
    ],
)
def test_double_s_is_the_time_optimal_rest_to_rest_move(h, vmax, amax, jmax):
    prof = double_s(h, vmax, amax, jmax)
    assert prof.duration == pytest.approx(brute_force_rest_to_rest(h, vmax, amax, jmax), rel=1e-6)
    t = np.linspace(0.0, prof.duration, 400_001)
    p, v, a = prof.evaluate(t)
    dt = t[1] - t[0]
    assert p[0] == 0.0 and p[-1] == h and v[0] == v[-1] == 0.0 and a[0] == a[-1] == 0.0
    assert v.max() <= vmax * (1 + 1e-12) and np.abs(a).max() <= amax * (1 + 1e-12)
    assert np.abs(np.diff(a) / dt).max() <= jmax * (1 + 1e-6)
    # the derivatives are those of the positions
    np.testing.assert_allclose(np.diff(p) / dt, 0.5 * (v[1:] + v[:-1]), atol=jmax * dt * dt)
    np.testing.assert_allclose(np.diff(v) / dt, 0.5 * (a[1:] + a[:-1]), atol=jmax * dt)


def random_move(rng):
    n = int(rng.integers(2, 8))
    q0 = rng.uniform(-2.0, 2.0, n)
    q1 = q0 + rng.uniform(-1.5, 1.5, n) * rng.choice([1e-3, 0.1, 1.0])
    vmax = rng.uniform(0.5, 3.0, n)
    amax = rng.uniform(2.0, 20.0, n)
    jmax = amax * rng.uniform(3.0, 30.0, n)
    return q0, q1, vmax, amax, jmax


_RNG = np.random.default_rng(20240611)
MOVES = [random_move(_RNG) for _ in range(12)]


@pytest.mark.parametrize("move_index", range(len(MOVES)))
def test_approach_is_the_synchronized_time_optimal_line_within_the_limits(move_index):
    q0, q1, vmax, amax, jmax = MOVES[move_index]
    move = plan_approach(q0, q1, vmax=vmax, amax=amax, jmax=jmax, period=T)
    q = move.q
    # exactly from the start to the target, at rest at both ends, a whole number of periods
    assert np.array_equal(q[0], q0) and np.array_equal(q[-1], q1)
    assert not move.dq[0].any() and not move.dq[-1].any()
    assert not move.ddq[0].any() and not move.ddq[-1].any()
    assert move.duration == move.periods * T
    # within every joint limit on finite differences (the servo's view)
    rest = np.concatenate([q[:1]] * 3 + [q] + [q[-1:]] * 3)  # standing before and after
    for order, lim in ((1, vmax), (2, amax), (3, jmax)):
        fd = np.abs(np.diff(rest, order, axis=0)) / T**order
        assert np.all(fd <= lim * (1 + 1e-9)), order
    # synchronized: every joint on the straight line, at the same share
    d = q1 - q0
    share = (q - q0) / d
    np.testing.assert_allclose(share, share[:, :1].repeat(len(d), axis=1), atol=1e-12)
    # time-optimal for the line: within 1 % or one period of the brute force
    best = synchronized_optimum(q0, q1, vmax, amax, jmax)
    assert best * (1 - 1e-6) <= move.duration <= max(best * 1.01, best + T)


def test_the_binding_joint_reaches_its_limits():
    q0 = np.zeros(3)
    q1 = np.array([2.0, -0.5, 0.1])  # joint 1 has the farthest to go at equal limits
    lim = np.ones(3)
    move = plan_approach(q0, q1, vmax=lim, amax=4 * lim, jmax=40 * lim, period=T)
    lam = move.stretch  # the period lock slows the optimal move by lam >= 1
    assert 1.0 <= lam < 1.0 + T / move.duration
    speed = np.abs(move.dq).max(axis=0) * lam
    np.testing.assert_allclose(speed, [1.0, 0.25, 0.05], rtol=2e-6)
    assert np.abs(move.ddq).max(axis=0)[0] * lam**2 == pytest.approx(4.0, rel=2e-6)


def test_no_move_is_no_period_and_bad_limits_are_input_errors():
    q = np.array([0.1, 0.2])
    move = plan_approach(q, q, vmax=[1, 1], amax=[1, 1], jmax=[1, 1], period=T)
    assert move.periods == 0 and move.duration == 0.0 and np.array_equal(move.q, q[None])
    with pytest.raises(InputError):
        plan_approach(q, q + 1, vmax=[1, np.inf], amax=[1, 1], jmax=[1, 1], period=T)
    with pytest.raises(InputError):
        plan_approach(q, q + 1, vmax=[1, 1], amax=[1, 1], jmax=[1, 1], period=0.0)
