"""A random ISS route (Node 2 -> EU Lab, info-aware) where the filter once diverged.

A relinearisation pass over the filter's history, one Gauss-Newton step in the
log-Cholesky coordinates, took Ixx from 0.2 to 147 kg m^2 at t = 10 s; the running
filter followed it to 1e9, gated 14 % of the run's measurements out and ended with
NEES 21. The pass passed the likelihood test (its slack grows with the history),
so the filter now also keeps only passes ending in a body the robot can be, by the
loop's own plausibility test.
"""

from __future__ import annotations

import numpy as np

import rattle6d
from rattle6d.world.routes import random_routes, route_scenario


def test_relinearisation_never_keeps_a_body_the_robot_cannot_be():
    base = rattle6d.load_scenario("iss_jpm_cargo")
    route = random_routes(30, 0, base)[13]
    assert route.name == "s0-r13-node_2-eu_lab"
    result = rattle6d.run(route_scenario(base, route), seed=0)
    s = result.summary
    counters = s["estimator_counters"]
    assert s["status"] == "reached"
    assert counters["rejected_outliers"] < 0.01 * counters["updates"]
    assert counters["repaired_covariance"] == 0
    assert s["nees"] < 29.6  # chi-square(10), 99.9 %
    moments = np.asarray(result.outcome.trace.theta_est)[:, 4:7]
    assert moments.max() < 2.0  # kg m^2: the robot with its bag is ~1
