"""The study route JPM -> Node 2 where a refused local plan once ended on the hatch.

Seed 2, nominal: the first local plan ends at rest at its waypoint; the second one
is refused (unsafe), and the loop flies the global plan ahead instead. Flown at the
plan's own timing (0.2 m/s while the robot stood still), the controller caught up at
full force, the force's moment about the bag-laden CoM took the whole pitch torque,
and the bag hit the hatch at t = 16 s. The fallback is now the plan's path retimed
from the robot's speed (:mod:`rattle6d.planning.retiming`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import rattle6d

ROUTE = Path(__file__).resolve().parents[2] / "tools" / "study" / "iss_route_jpm_node2.toml"


def test_a_refused_local_plan_is_replaced_by_a_flyable_segment():
    scenario = rattle6d.load_scenario(ROUTE)
    result = rattle6d.run(scenario, seed=2, nominal=True)
    s = result.summary
    assert s["fallbacks"]["local_plan"] >= 1  # the global segment was flown
    assert s["status"] == "reached", (s["status"], s["events"][-3:])
    assert s["min_clearance_m"] > scenario.global_planner.inflation_margin_m
    # The reference never asked for more than the robot could follow: peak speed at the
    # flight-mode limit (2 %), as everywhere else.
    v = np.linalg.norm(np.asarray(result.outcome.trace.x_true)[:, 7:10], axis=1)
    assert v.max() <= 1.02 * scenario.limits.velocity_mps
