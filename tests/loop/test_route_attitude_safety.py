"""The random ISS route where the cargo bag once hit a hatch (JPM -> Node 2 -> US Lab).

With a filter that diverged to a body of ~150 kg m^2 about x and z (truth 0.23 and
0.98), the robot tracking that model turned 37 degrees off its planned attitude and
the bag rose into the top of the hatch into Node 2 at t = 31 s (nominal, seed 0).
The loop now hands the planners only bodies that fit in the robot's ball
(``test_model_guard``); this runs the route itself past that moment.
"""

from __future__ import annotations

from pathlib import Path

import rattle6d

ROUTE = Path(__file__).resolve().parents[2] / "tools" / "study" / "iss_route_jpm_us_lab.toml"


def test_nominal_run_keeps_the_bag_clear_of_the_hatch():
    scenario = rattle6d.load_scenario(ROUTE, ["run.time_limit_s=35.0"])
    result = rattle6d.run(scenario, seed=0, nominal=True)
    s = result.summary
    assert s["status"] == "timeout" and s["sim_time_s"] > 34.0
    assert s["min_clearance_m"] > 0.02  # the inflation margin of the planners
    assert s["nees"] < 29.6  # chi-square(10) 99.9 %: the filter stayed consistent
