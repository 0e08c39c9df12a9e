"""Issue 12's property: random programs with random stops, dwells and feeds.

Every stop exact and at rest, every dwell exactly its whole periods, every
segment feed held, and every limit held on finite differences of the
samples (independent of the planner's own checks).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interp_helpers import servo_fd
from program_helpers import fit

from nurbscli.job import interpolate
from nurbscli.plan import Limits

PERIOD = 2e-3
LIMITS = Limits(period=PERIOD, tol=2e-6, vmax=0.15, amax=2.0, jmax=100.0)
# the finite-difference slack of the planner tests (a servo step's rounding)
SLACK = 1.01


def random_program(rng: np.random.Generator, m: int):
    """m waypoints 20-60 mm apart, random interior stops with dwells, feeds on some segments."""
    steps = rng.normal(size=(m - 1, 3))
    steps *= (rng.uniform(0.02, 0.06, m - 1) / np.linalg.norm(steps, axis=1))[:, None]
    points = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    stop = [None] + [bool(b) or None for b in rng.random(m - 2) < 0.5] + [None]
    dwell = [float(rng.uniform(0.003, 0.05)) if s and rng.random() < 0.6 else None for s in stop]
    feed = [None] + [float(rng.uniform(0.02, 0.1)) if rng.random() < 0.4 else None for _ in steps]
    return points, stop, dwell, feed


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(3, 6))
def test_random_programs_stop_dwell_and_hold_their_feeds(seed, m):
    rng = np.random.default_rng(seed)
    points, stop, dwell, feed = random_program(rng, m)
    program = fit(points, stop=stop, dwell=dwell, feed=feed)
    result = interpolate(program, LIMITS, bound=False)
    sp = result.setpoints
    fd = servo_fd(sp, PERIOD)
    assert fd["speed"] <= SLACK * LIMITS.vmax, fd
    assert fd["accel"] <= SLACK * LIMITS.amax, fd
    assert fd["jerk"] <= SLACK * LIMITS.jmax, fd
    assert sp.chord_error.max() <= LIMITS.tol
    for st_ in program.stops:
        at = np.flatnonzero(np.linalg.norm(sp.xyz - points[st_.waypoint - 1], axis=1) <= 1e-9)
        assert at.size, f"no setpoint on stop waypoint {st_.waypoint}"
        assert np.all(sp.feed[at] == 0.0)
        # the rows at the stop: the arrival, then one repeated row per dwell period
        assert at.size - 1 == math.ceil(st_.dwell / PERIOD - 1e-9), (at.size, st_.dwell)
        assert np.all(np.diff(at) == 1)
    step = np.linalg.norm(np.diff(sp.xyz, axis=0), axis=1) / PERIOD
    for segment in program.feeds:
        inside = (sp.u[1:] > segment.u0) & (sp.u[:-1] < segment.u1)
        # a step that straddles the segment's end may run at the neighbour's speed
        strict = inside & (sp.u[:-1] >= segment.u0) & (sp.u[1:] <= segment.u1)
        assert step[strict].max(initial=0.0) <= SLACK * segment.vmax, segment
