"""The jerk-limited feed: a sequential LP near the jerk-limited optimum, and the double-S.

The contract of the package:

* :func:`plan_jerk` (a :class:`JerkProblem` on the planning grid to a
  :class:`JerkPlan`) and :func:`replan` (the same after some limits came
  down, from the previous plan);
* :func:`slp_on_nodes` (:class:`NodePlan`): the same sequential LP on a
  problem's own nodes, for comparisons with other solvers (the tests'
  brute force); :func:`interval_time`;
* :class:`JerkProfile`, the plan as s(t) in closed form per interval
  (:func:`interval_jerk_max`: the exact largest jerk of each interval);
* :class:`DoubleSProfile`, :func:`double_s_duration`, :func:`double_s_phases`: the
  analytic rest-to-rest 7-phase move on a line.

Modules: ``scurve`` (the double-S; the rest piece's caps), ``timeprofile``
(the closed-form profile and the proof of the sampled bounds), ``problem``
(the limits on a grid, moved to other nodes), ``lpgrid`` (rest nodes,
cruises, the refined LP grid), ``layout`` (the LP-grid problem: folded
nodes, rest pieces, the first iterate), ``lp`` (one SLP step) and ``slp``
(windows, sweeps, line search, trust region).
"""

from nurbscli.plan.jerk.lp import interval_time
from nurbscli.plan.jerk.problem import InnerNodes, JerkProblem
from nurbscli.plan.jerk.scurve import DoubleSProfile, double_s_duration, double_s_phases
from nurbscli.plan.jerk.slp import JerkPlan, NodePlan, plan_jerk, replan, slp_on_nodes
from nurbscli.plan.jerk.timeprofile import NORMAL, JerkProfile, interval_jerk_max

__all__ = [
    "DoubleSProfile",
    "InnerNodes",
    "JerkPlan",
    "JerkProblem",
    "JerkProfile",
    "NORMAL",
    "NodePlan",
    "double_s_duration",
    "double_s_phases",
    "interval_jerk_max",
    "interval_time",
    "plan_jerk",
    "replan",
    "slp_on_nodes",
]
