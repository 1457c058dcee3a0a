"""Time shortcuts: replace a stretch of a trajectory by a faster steer between its end states.

The randomised shortcutting of Hauser and Ng-Thow-Hing ("Fast smoothing of
manipulator trajectories using optimal bounded-acceleration shortcuts", ICRA
2010): draw two times ``t_a < t_b`` of the trajectory, steer from the state at
``t_a`` to the state at ``t_b`` (positions *and* velocities,
:func:`~rattle6d.planning.steer.steer`, the time-optimal synchronised profile),
and keep the steer when it is faster than the stretch it replaces and it, and
the two cut edges around it, pass the edge check. The trajectory stays a chain
of constant-force edges inside the force box and the speed norm, it only gets
faster (and, the steers being near straight, shorter). The times come from a
generator seeded by the plan's seed: same seed, same result.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable

import numpy as np

from rattle6d.planning.edge_checker import EdgeChecker
from rattle6d.planning.global_plan import propagate
from rattle6d.planning.shortcut import SteerFn
from rattle6d.planning.steer import Steer

#: Shortest stretch worth replacing [s] (shorter ones gain nothing measurable).
MIN_SPAN_S = 1.0
#: Least gain for a replacement [s].
MIN_GAIN_S = 1e-3


#: A chain of constant-force edges, ``states[k]`` -> ``states[k + 1]`` under
#: ``forces_N[k]``: the same record as a steer's.
Edges = Steer


def _locate(times: list[float], t: float) -> tuple[int, float]:
    k = min(max(bisect.bisect_right(times, t) - 1, 0), len(times) - 2)
    return k, t - times[k]


def shortcut_times(
    edges: Edges,
    steer_fn: SteerFn,
    lower_bound_fn: Callable[[np.ndarray, np.ndarray], float],
    checker: EdgeChecker,
    mass_kg: float,
    iterations: int,
    seed: int,
    expired: Callable[[], bool],
) -> tuple[Edges, int, bool]:
    """Randomised time shortcuts (see the module docstring).

    Args:
        edges: The trajectory.
        steer_fn: ``(x0, x1) -> Steer | None``.
        lower_bound_fn: ``(x0, x1) ->`` a lower bound of the steer's duration [s].
        checker: Edge checker of the planner's world.
        mass_kg: Mass of the plan [kg].
        iterations: Pairs of times drawn.
        seed: Seed of the generator of the times.
        expired: Whether the planning time limit is reached.

    Returns:
        The trajectory, the number of accepted shortcuts and whether the time
        limit stopped it.
    """
    rng = np.random.default_rng(seed)
    states, forces, durations = edges.states, edges.forces_N, edges.durations_s
    accepted = 0
    times = [0.0, *np.cumsum(durations).tolist()]
    for _ in range(iterations):
        if expired():
            return Edges(states, forces, durations), accepted, True
        t_a, t_b = sorted(rng.uniform(0.0, times[-1], 2).tolist())
        if t_b - t_a < MIN_SPAN_S:
            continue
        ka, tau_a = _locate(times, t_a)
        kb, tau_b = _locate(times, t_b)
        x_a = propagate(states[ka], forces[ka], mass_kg, tau_a)
        x_b = propagate(states[kb], forces[kb], mass_kg, tau_b)
        if lower_bound_fn(x_a, x_b) > (t_b - t_a) - MIN_GAIN_S:
            continue  # no steer between them can be faster
        s = steer_fn(x_a, x_b)
        if s is None or s.duration_s > (t_b - t_a) - MIN_GAIN_S:
            continue
        head_cut = tau_a > 1e-9
        tail_rest = float(durations[kb]) - tau_b
        tail_cut = tail_rest > 1e-9
        # the cut edges are pieces of checked edges, but their samples are new
        if not checker.chain_is_free(s.states, s.forces_N, s.durations_s):
            continue
        if head_cut and not checker.edge_is_free(states[ka], forces[ka], tau_a):
            continue
        if tail_cut and not checker.edge_is_free(x_b, forces[kb], tail_rest):
            continue
        new_states = [states[: ka + 1]] if head_cut else [states[:ka]]
        new_forces = [forces[:ka]] + ([forces[ka : ka + 1]] if head_cut else [])
        new_durations = [durations[:ka]] + ([np.array([tau_a])] if head_cut else [])
        new_states.append(x_a[None])
        new_states.append(s.states[1:-1])
        new_forces.append(s.forces_N)
        new_durations.append(s.durations_s)
        if tail_cut:
            new_states.append(x_b[None])
            new_forces.append(forces[kb : kb + 1])
            new_durations.append(np.array([tail_rest]))
        new_states.append(states[kb + 1 :])
        new_forces.append(forces[kb + 1 :])
        new_durations.append(durations[kb + 1 :])
        states = np.vstack(new_states)
        forces = np.vstack(new_forces)
        durations = np.concatenate(new_durations)
        times = [0.0, *np.cumsum(durations).tolist()]
        accepted += 1
    return Edges(states, forces, durations), accepted, False
