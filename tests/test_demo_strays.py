"""The demo's two 'strays' warnings are true (new-user finding d).

``make run`` warns that the curve strays 8.3 mm from the straight lines
between waypoints 5-6 and 6-7 of samples/ffsr_demo.yaml. No waypoint is off
the curve: the interpolating fit passes all eleven exactly, and the
warning is the spec's (formats-2 section 9): the curve leaves a segment by
more than both 0.1 x the segment and 1 mm. The demo's tight bend (chosen so
that the constant feed breaks the chord tolerance, as in the paper's Fig. 7)
bulges that far, measured here independently of the fit's report.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nurbscli.curve import FitOptions
from nurbscli.job import fit_file

DEMO = Path(__file__).resolve().parents[1] / "samples" / "ffsr_demo.yaml"


def _deviation(curve, a, b, u0, u1) -> float:
    """[m] the largest distance of the curve on [u0, u1] from the segment a-b."""
    c = curve(np.linspace(u0, u1, 20001))
    ab = b - a
    t = np.clip(((c - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return float(np.linalg.norm(c - (a + t[:, None] * ab), axis=1).max())


def test_the_demo_strays_are_true_and_only_in_its_tight_bend(capsys):
    fit = fit_file(str(DEMO), FitOptions())
    err = capsys.readouterr().err.splitlines()
    p, u = np.asarray(fit.waypoints), np.asarray(fit.params)
    assert len(p) == 11 and np.abs(fit.curve(u) - p).max() <= 1e-12  # every point on the curve
    strays = []
    for i in range(len(p) - 1):
        dev = _deviation(fit.curve, p[i], p[i + 1], u[i], u[i + 1])
        if dev > max(0.1 * np.linalg.norm(p[i + 1] - p[i]), 1e-3):
            strays.append((i + 1, i + 2, dev))
    assert [s[:2] for s in strays] == [(5, 6), (6, 7)]
    assert [line.split(": ", 2)[2] for line in err] == [
        f"waypoints {a}-{b}: the curve strays {1e3 * d:.3f} mm from the straight line between them"
        for a, b, d in strays
    ]
