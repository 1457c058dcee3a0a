"""Built local planners kept in a process for the next run of the same settings.

Building the information-aware local planner's NLPs is most of a run's setup
(about 1 s of the granite scenarios' 1.5 s). A process that runs many runs, a
campaign worker, builds them once per distinct planner and reuses them: the
component factory (:func:`rattle6d.loop.components.build_local_planner`) asks
:data:`LOCAL_PLANNERS`, which is off unless :func:`enable_planner_cache` turned
it on (a single run gains nothing from it).

A planner is reused only for an identical key: the pickled bytes of everything
its built Functions are made of, i.e. the local planner's settings without the
fields read per plan (:data:`RUNTIME_FIELDS`), the mode, the limits, the twist
noise its information assumes and the world constraints. A hit hands out a
shallow copy of a planner that never planned, so it starts as a fresh one does
(no previous plan, no last estimate); its ``settings`` and ``limits`` are
rebound to the run's own objects (the per-plan fields are read through them),
and only the NLPs and Functions, which never change once built, are shared.
Solves run in forked children (:mod:`rattle6d.deadline`), so nothing a run
solves leaves state in a shared solver.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import pickle
import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

#: Local planner settings read at every plan through ``planner.settings`` (the gamma
#: schedule is the loop's, the deadline the replan's), never by the built NLPs: they
#: are left out of the key, so a gamma sweep reuses one build.
RUNTIME_FIELDS = ("gamma", "replan_period_s", "time_budget_fraction")

#: Distinct planners kept per process (a world change in a run adds one).
DEFAULT_MAX_ENTRIES = 4


@dataclass
class CacheStats:
    """What the cache did in this process.

    Attributes:
        hits: Planners handed out from the cache.
        misses: Planners built.
        build_s: Wall time spent building them [s].
    """

    hits: int = 0
    misses: int = 0
    build_s: float = 0.0

    @property
    def saved_s(self) -> float:
        """Build time the hits did not spend (at the mean build time) [s]."""
        return self.hits * self.build_s / self.misses if self.misses else 0.0


class PlannerCache:
    """Least-recently-used store of built local planners, keyed by what they are built from."""

    def __init__(self) -> None:
        self.max_entries = 0
        self.stats = CacheStats()
        self._entries: OrderedDict[str, Any] = OrderedDict()

    @property
    def enabled(self) -> bool:
        """Whether planners are kept."""
        return self.max_entries > 0

    def configure(self, max_entries: int) -> None:
        """Keep up to ``max_entries`` planners (0 turns the cache off and empties it)."""
        self.max_entries = max(0, int(max_entries))
        while len(self._entries) > self.max_entries:
            self._entries.popitem(last=False)

    def clear(self) -> None:
        """Forget every planner and the statistics."""
        self._entries.clear()
        self.stats = CacheStats()

    def __len__(self) -> int:
        return len(self._entries)

    def planner(
        self,
        settings: Any,
        mode: Any,
        limits: Any,
        twist_std: Sequence[float],
        constraints: Sequence[Any],
        build: Callable[[], Any],
    ) -> Any:
        """The planner ``build()`` makes, from the cache when one of this key was built.

        Args:
            settings: The run's local planner settings.
            mode: The mode.
            limits: The run's limits.
            twist_std: Twist noise the information assumes.
            constraints: World constraints in planner coordinates.
            build: Builds the planner (called on a miss, or always when disabled).
        """
        if not self.enabled:
            return build()
        key = planner_key(settings, mode, limits, twist_std, constraints)
        prototype = self._entries.get(key)
        if prototype is None:
            t0 = time.perf_counter()
            prototype = build()
            self.stats.build_s += time.perf_counter() - t0
            self.stats.misses += 1
            self._entries[key] = prototype
            self.configure(self.max_entries)
        else:
            self.stats.hits += 1
            self._entries.move_to_end(key)
        planner = copy.copy(prototype)  # the prototype itself never plans
        planner.settings = settings
        planner.limits = limits
        return planner


def planner_key(
    settings: Any,
    mode: Any,
    limits: Any,
    twist_std: Sequence[float],
    constraints: Sequence[Any],
) -> str:
    """Digest of everything a local planner's built Functions are made of."""
    build_fields = {
        f.name: getattr(settings, f.name)
        for f in dataclasses.fields(settings)
        if f.name not in RUNTIME_FIELDS
    }
    material = (
        type(settings).__qualname__,
        build_fields,
        mode,
        limits,
        tuple(float(v) for v in twist_std),
        tuple(constraints),
    )
    return hashlib.sha256(pickle.dumps(material, protocol=5)).hexdigest()


#: The process's cache of local planners (off until :func:`enable_planner_cache`).
LOCAL_PLANNERS = PlannerCache()


def enable_planner_cache(max_entries: int = DEFAULT_MAX_ENTRIES) -> PlannerCache:
    """Keep built local planners in this process (campaign workers call this once)."""
    LOCAL_PLANNERS.configure(max_entries)
    return LOCAL_PLANNERS
