r"""Random ISS routes: start and goal in different modules, valid for the robot volume.

A route joins a start in one module to a goal in another
(:mod:`rattle6d.world.iss_modules`). :func:`random_routes` draws them from a
seed, and :func:`route_scenario` turns one into a scenario of a base ISS
scenario (same robot, payload and settings; start, goal and planner bounds
replaced), validated by the same cross-section checks as a loaded file.

What "valid" means. Both endpoints are refused or accepted by the base
scenario's own global planner (built by
:func:`~rattle6d.loop.components.build_global_planner` for the route), at zero
velocity: :meth:`~rattle6d.planning.kinorrt.KinoPlanner.state_error`, i.e. the
robot volume at the start attitude, grown by the planner's inflation margin,
free and inside the planner bounds. The goal is also checked with the exact
robot parts at the goal attitude (grown by the same margin), so a robot that
arrives turned that way is free too (the loop ends a run on the goal position
and speed; the goal attitude is drawn and plotted, not steered to). The planner bounds
are the bounding box of the keep-in boxes of every module on the chain from
the start's module to the goal's, so no route is cut off by them.

Reachability. A route is kept only when a chain of free balls joins its
endpoints inside the planner bounds
(:func:`~rattle6d.collision.reachability.balls_join`): a proof that the
planning volume can move from one to the other without touching anything.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from rattle6d.collision.reachability import balls_join
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.exceptions import ScenarioError
from rattle6d.loop.components import build_global_planner, prior_body
from rattle6d.model.robot import load_robot
from rattle6d.planning.kinorrt import KinoPlanner
from rattle6d.scenario.loader import check_scenario, load_scenario
from rattle6d.scenario.scenario import Scenario
from rattle6d.world.geometry import Vec3
from rattle6d.world.iss_modules import (
    FORWARD_MODULES,
    IssModule,
    iss_modules,
    module_path,
    modules_at,
    union_bounds,
)

Quat = tuple[float, float, float, float]
AttitudeSet = Literal["identity", "yaw90", "uniform"]
#: Attitude sets: body axes on the ISS axes, yawed by a multiple of 90 deg, or uniform.
ATTITUDE_SETS: tuple[str, ...] = ("identity", "yaw90", "uniform")
#: Base scenario of the routes: Astrobee with the cargo bag, NASA zones.
BASE_SCENARIO = "iss_jpm_cargo"
_H = math.sqrt(0.5)
#: Yaw 0, 90, 180 and 270 deg about the ISS z axis.
_YAW90: tuple[Quat, ...] = (
    (0.0, 0.0, 0.0, 1.0),
    (0.0, 0.0, _H, _H),
    (0.0, 0.0, 1.0, 0.0),
    (0.0, 0.0, _H, -_H),
)


@dataclass(frozen=True)
class Route:
    """One start-goal pair across ISS modules.

    Attributes:
        index: Position in the generated sequence.
        seed: Seed of the sequence.
        start_module: Module holding the start.
        goal_module: Module holding the goal.
        start_position_m: Start CM0 position, ISS frame [m].
        goal_position_m: Goal CM0 position [m].
        start_attitude_quat_xyzw: Start attitude (x, y, z, w).
        goal_attitude_quat_xyzw: Goal attitude.
        modules: Chain of modules from the start's to the goal's.
        bounds_min_m: Lower corner of the planner bounds [m].
        bounds_max_m: Upper corner of the planner bounds [m].
    """

    index: int
    seed: int
    start_module: str
    goal_module: str
    start_position_m: Vec3
    goal_position_m: Vec3
    start_attitude_quat_xyzw: Quat
    goal_attitude_quat_xyzw: Quat
    modules: tuple[str, ...]
    bounds_min_m: Vec3
    bounds_max_m: Vec3

    @property
    def name(self) -> str:
        """Short label, e.g. ``s7-r03-jpm-node_2``."""
        return f"s{self.seed}-r{self.index:02d}-{self.start_module}-{self.goal_module}"

    @property
    def distance_m(self) -> float:
        """Straight-line distance start - goal [m]."""
        return math.dist(self.start_position_m, self.goal_position_m)

    def to_dict(self) -> dict:
        """JSON-ready fields (and the name and distance)."""
        d = dataclasses.asdict(self)
        d.update(name=self.name, distance_m=self.distance_m)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def route_scenario(base: Scenario, route: Route) -> Scenario:
    """The base scenario flown along a route, validated like a loaded file.

    Robot, payload, world and every settings section are the base's; the start
    (at rest), the goal position and attitude and the global planner bounds are
    the route's. :func:`~rattle6d.scenario.loader.check_scenario` is run on it.

    Raises:
        ScenarioError: The route's endpoints fail the scenario checks.
    """
    s = dataclasses.replace(
        base,
        name=f"{base.name}@{route.name}",
        description=(
            f"{base.name} along random ISS route {route.index} of seed {route.seed}: "
            f"{' -> '.join(route.modules)}"
        ),
        start=dataclasses.replace(
            base.start,
            position_m=route.start_position_m,
            velocity_mps=(0.0, 0.0, 0.0),
            attitude_quat_xyzw=route.start_attitude_quat_xyzw,
            angular_velocity_body_radps=(0.0, 0.0, 0.0),
        ),
        goal=dataclasses.replace(
            base.goal,
            position_m=route.goal_position_m,
            attitude_quat_xyzw=route.goal_attitude_quat_xyzw,
        ),
        global_planner=dataclasses.replace(
            base.global_planner, bounds_min_m=route.bounds_min_m, bounds_max_m=route.bounds_max_m
        ),
    )
    check_scenario(s, base.source if base.source is not None else s.name)  # type: ignore[arg-type]
    return s


def random_routes(
    n: int,
    seed: int,
    base: Scenario | str = BASE_SCENARIO,
    *,
    modules: Sequence[str] = FORWARD_MODULES,
    pairs: Sequence[tuple[str, str]] | None = None,
    attitudes: AttitudeSet = "yaw90",
    min_distance_m: float = 1.0,
    max_distance_m: float = math.inf,
    reachable: bool = True,
    max_draws: int = 400,
) -> tuple[Route, ...]:
    """Draw ``n`` routes from a seed (route ``i`` does not depend on ``n``).

    Module pairs cycle through every ordered pair of ``modules`` (or ``pairs``),
    shuffled anew each cycle; for each route, attitudes and endpoints (uniform
    in the module's boxes, by volume) are drawn until both endpoints are valid,
    in different modules, ``min_distance_m`` to ``max_distance_m`` apart and (``reachable``)
    joined by a chain of free balls (see the module docstring).

    Args:
        n: Number of routes.
        seed: Seed of the draws (NumPy PCG64).
        base: Base ISS scenario, or a shipped scenario's name; the modules are
            those of its keep-in boxes (NASA's for the shipped ISS scenarios).
        modules: Modules the endpoints may lie in (names of
            :data:`~rattle6d.world.iss_modules.ISS_MODULE_ORIGINS_M`).
        pairs: (start module, goal module) pairs to cycle through instead.
        attitudes: ``identity``, ``yaw90`` (about the ISS z axis) or ``uniform``.
        min_distance_m: Smallest straight-line distance start - goal [m].
        max_distance_m: Largest one [m].
        reachable: Keep only routes proven reachable inside the planner bounds.
        max_draws: Draws per route before giving up.

    Returns:
        The routes.

    Raises:
        ScenarioError: Bad arguments, or no valid route in ``max_draws`` draws.
    """
    scenario = load_scenario(base) if isinstance(base, str) else base
    if scenario.mode.planar:
        raise ScenarioError(f"random routes need an iss scenario, got {scenario.mode.name}")
    if n < 0 or attitudes not in ATTITUDE_SETS:
        raise ScenarioError(
            f"random_routes needs n >= 0 and attitudes in {ATTITUDE_SETS}, got {n}, {attitudes!r}"
        )
    found = iss_modules(scenario.world.keep_in)
    pairs = _pairs(found, modules, pairs)
    robot = load_robot(scenario.robot)
    draw = _Draw(scenario, found, robot.collision_parts, prior_body(scenario, robot).mass_kg)
    rng = np.random.default_rng(seed)
    routes: list[Route] = []
    order: list[tuple[str, str]] = []
    for i in range(n):
        if not order:
            order = [pairs[j] for j in rng.permutation(len(pairs))]
        a, b = order.pop(0)
        reasons: dict[str, int] = {}
        for _ in range(max_draws):
            route, why = draw.route(
                rng, i, seed, a, b, attitudes, (min_distance_m, max_distance_m), reachable
            )
            if route is not None:
                routes.append(route)
                break
            reasons[why] = reasons.get(why, 0) + 1
        else:
            raise ScenarioError(
                f"no valid route {a} -> {b} in {max_draws} draws (seed {seed}, route {i}): "
                + ", ".join(f"{k}: {v}" for k, v in sorted(reasons.items()))
            )
    return tuple(routes)


def _pairs(found: dict[str, IssModule], modules, pairs) -> list[tuple[str, str]]:
    if pairs is None:
        pairs = [(a, b) for a in modules for b in modules if a != b]
    pairs = [tuple(p) for p in pairs]
    for p in pairs:
        if len(p) != 2 or p[0] == p[1] or not all(m in found for m in p):
            raise ScenarioError(
                f"route pairs must be two different modules of {', '.join(found)}, got {p!r}"
            )
    if not pairs:
        raise ScenarioError("random routes need at least two modules (one ordered pair)")
    return pairs  # type: ignore[return-value]


def _attitude(rng: np.random.Generator, kind: str) -> Quat:
    if kind == "identity":
        return (0.0, 0.0, 0.0, 1.0)
    if kind == "yaw90":
        return _YAW90[int(rng.integers(4))]
    q = rng.normal(size=4)  # uniform on the unit sphere of quaternions
    q = q / np.linalg.norm(q)
    return tuple(float(v) for v in q)  # type: ignore[return-value]


class _Draw:
    """Draws of one route: planners per (bounds, start attitude), endpoint checks."""

    def __init__(self, base: Scenario, modules: dict[str, IssModule], parts, mass_kg: float):
        self.base, self.modules, self.parts, self.mass_kg = base, modules, parts, mass_kg
        self._planners: dict[tuple, KinoPlanner] = {}

    def planner(self, bounds, attitude: Quat) -> KinoPlanner:
        key = (bounds, attitude)
        if key not in self._planners:
            s = dataclasses.replace(
                self.base,
                start=dataclasses.replace(self.base.start, attitude_quat_xyzw=attitude),
                global_planner=dataclasses.replace(
                    self.base.global_planner, bounds_min_m=bounds.min_m, bounds_max_m=bounds.max_m
                ),
            )
            self._planners[key] = build_global_planner(s, self.parts, mass_kg=self.mass_kg)
        return self._planners[key]

    def point(self, rng: np.random.Generator, module: str) -> Vec3:
        m = self.modules[module]
        w = m.volumes_m3
        box = m.boxes[int(rng.choice(len(w), p=w / w.sum()))]
        return tuple(float(v) for v in rng.uniform(box.min_m, box.max_m))  # type: ignore

    def route(self, rng, i, seed, a, b, attitudes, distance_m, reachable):
        """A route, or ``None`` and why the draw was refused."""
        chain = module_path(self.modules, a, b)
        bounds = union_bounds([box for m in chain for box in self.modules[m].boxes])
        q_start, q_goal = _attitude(rng, attitudes), _attitude(rng, attitudes)
        start, goal = self.point(rng, a), self.point(rng, b)
        if b in modules_at(self.modules, start) or a in modules_at(self.modules, goal):
            return None, "endpoint on a shared face"
        if not distance_m[0] <= math.dist(start, goal) <= distance_m[1]:
            return None, "distance out of range"
        kp = self.planner(bounds, q_start)
        if kp.state_error(start, (0.0, 0.0, 0.0)) is not None:
            return None, "start not free"
        if kp.state_error(goal, (0.0, 0.0, 0.0)) is not None:
            return None, "goal not free"
        margin = kp.settings.inflation_margin_m
        if kp.collision.parts_distance_m(goal, rotation_from_quat_xyzw(q_goal)) <= margin:
            return None, "goal not free at the goal attitude"
        if reachable:
            if not balls_join(kp.collision, start, goal):
                return None, "not proven reachable"
        route = Route(
            i, seed, a, b, start, goal, q_start, q_goal, chain, bounds.min_m, bounds.max_m
        )
        try:
            route_scenario(self.base, route)
        except ScenarioError:
            return None, "scenario checks"
        return route, ""
