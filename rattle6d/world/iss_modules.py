"""The ISS modules of NASA's keep-in zone data, and which modules join which.

NASA's keep-in file (``scenarios/zones/iss_keepin.json``, the Astrobee flight
software's ``ISS_US_FREEDOM`` set) is a list of boxes with no module names.
Each box is given to the module whose origin is nearest the box's centre; the
origins are the module frames of NASA's ISS model (Astrobee
``description/urdf/iss.urdf.xacro``), in the ISS frame [m]. Those frames sit
at the centre of the nodes and at the Node 2 hatch of the US Lab, JPM and EU
Lab, so the short vestibule boxes of a hatch go to the module beyond it (the
Node 2 / JPM vestibule is the JPM's, the US Lab / Node 1 vestibule Node 1's).
On the shipped file this gives:

========  ==========================  ==================================
module    keep-in boxes (file order)  what they are
========  ==========================  ==================================
us_lab    1, 2, 14                    the Lab, its forward hatch and the
                                      Node 2 aft vestibule
node_2    15, 16, 19                  Node 2 aft tube, centre, forward port
jpm       5, 6, 7, 18                 hatch, pressurised module, aft end,
                                      Node 2 port vestibule
eu_lab    3, 4, 17                    hatch, Columbus, Node 2 starboard
                                      vestibule
node_1    0, 8-13, 20                 Node 1 and its hatches
node_3    21, 22                      Node 3
cupola    23, 24, 25                  the Cupola below Node 3
========  ==========================  ==================================

Two modules are adjacent when a box of one touches or overlaps a box of the
other (the hatches); :func:`module_path` is the shortest chain of modules
between two.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rattle6d.exceptions import ScenarioError
from rattle6d.world.geometry import AlignedBox, Vec3
from rattle6d.world.zones import load_zone_file

#: Module origins in the ISS frame [m] (NASA Astrobee ``iss.urdf.xacro``).
ISS_MODULE_ORIGINS_M: dict[str, Vec3] = {
    "us_lab": (6.3085472, 0.0064770, 4.8508920),
    "node_2": (10.9344206, 0.0107442, 4.8558958),
    "jpm": (10.9358938, -2.3364698, 4.8505872),
    "eu_lab": (10.9325664, 2.3509732, 4.8505872),
    "node_1": (-4.4630848, -0.0027432, 4.8508666),
    "node_3": (-4.4586144, -6.6356992, 4.8434244),
    "cupola": (-4.4586144, -6.8356992, 6.8434244),
}

#: The US segment forward of Node 1: the modules of the paper's ISS runs and their neighbours.
FORWARD_MODULES: tuple[str, ...] = ("us_lab", "node_2", "jpm", "eu_lab")

#: Largest gap between two boxes that still counts as touching [m].
_TOUCH_M = 1e-6


@dataclass(frozen=True)
class IssModule:
    """One ISS module: the keep-in boxes that form it.

    Attributes:
        name: Module name (a key of :data:`ISS_MODULE_ORIGINS_M`).
        origin_m: Module frame origin in the ISS frame [m].
        boxes: Its keep-in boxes.
        box_indices: Their positions in the zone file.
    """

    name: str
    origin_m: Vec3
    boxes: tuple[AlignedBox, ...]
    box_indices: tuple[int, ...]

    @property
    def bounds(self) -> AlignedBox:
        """Bounding box of the module's boxes."""
        return union_bounds(self.boxes)

    @property
    def volumes_m3(self) -> np.ndarray:
        """Volume of each box [m^3]."""
        return np.array([float(np.prod(b.size_m)) for b in self.boxes])

    def contains(self, point_m: Sequence[float]) -> bool:
        """Whether a point lies in one of the module's boxes."""
        p = np.asarray(point_m, dtype=float)
        return any(bool(b.contains(p)[0]) for b in self.boxes)


def union_bounds(boxes: Sequence[AlignedBox]) -> AlignedBox:
    """Smallest box holding every box of ``boxes``."""
    lo = np.min([b.min_m for b in boxes], axis=0)
    hi = np.max([b.max_m for b in boxes], axis=0)
    return AlignedBox(tuple(lo.tolist()), tuple(hi.tolist()))  # type: ignore[arg-type]


def shipped_keep_in() -> tuple[AlignedBox, ...]:
    """The boxes of the shipped NASA keep-in file (``scenarios/zones/iss_keepin.json``)."""
    from rattle6d.resources import scenarios_dir

    return load_zone_file(Path(scenarios_dir()) / "zones" / "iss_keepin.json").boxes


def iss_modules(
    keep_in: Sequence[AlignedBox] | None = None,
    origins_m: dict[str, Vec3] | None = None,
) -> dict[str, IssModule]:
    """The modules of a keep-in set: each box goes to the origin nearest its centre.

    Args:
        keep_in: Keep-in boxes in the ISS frame (default: the shipped NASA file).
        origins_m: Module origins (default: :data:`ISS_MODULE_ORIGINS_M`).

    Returns:
        The modules holding at least one box, by name, in the order of ``origins_m``.
    """
    boxes = tuple(shipped_keep_in() if keep_in is None else keep_in)
    origins = ISS_MODULE_ORIGINS_M if origins_m is None else origins_m
    if not boxes or not origins:
        raise ScenarioError("iss_modules needs at least one keep-in box and one module origin")
    names = list(origins)
    o = np.array([origins[n] for n in names], dtype=float)
    owner = [
        names[int(np.argmin(np.linalg.norm(o - np.asarray(b.center_m), axis=1)))] for b in boxes
    ]
    modules = {}
    for name in names:
        idx = tuple(i for i, w in enumerate(owner) if w == name)
        if idx:
            modules[name] = IssModule(name, origins[name], tuple(boxes[i] for i in idx), idx)
    return modules


def _touch(a: AlignedBox, b: AlignedBox) -> bool:
    return all(
        a.min_m[i] <= b.max_m[i] + _TOUCH_M and b.min_m[i] <= a.max_m[i] + _TOUCH_M
        for i in range(3)
    )


def module_adjacency(modules: dict[str, IssModule]) -> dict[str, tuple[str, ...]]:
    """Neighbours of each module (a box of one touches or overlaps a box of the other)."""
    return {
        a: tuple(
            b
            for b in modules
            if b != a and any(_touch(x, y) for x in modules[a].boxes for y in modules[b].boxes)
        )
        for a in modules
    }


def module_path(modules: dict[str, IssModule], start: str, goal: str) -> tuple[str, ...]:
    """Shortest chain of adjacent modules from ``start`` to ``goal`` (both included).

    Raises:
        ScenarioError: An unknown module, or no chain joins them.
    """
    for name in (start, goal):
        if name not in modules:
            raise ScenarioError(f"module must be one of {', '.join(modules)}, got {name!r}")
    nxt = module_adjacency(modules)
    parent: dict[str, str | None] = {start: None}
    queue = deque([start])
    while queue:
        cur = queue.popleft()
        if cur == goal:
            path = [cur]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])  # type: ignore[arg-type]
            return tuple(reversed(path))
        for m in nxt[cur]:
            if m not in parent:
                parent[m] = cur
                queue.append(m)
    raise ScenarioError(f"no chain of touching keep-in boxes joins {start} to {goal}")


def modules_at(modules: dict[str, IssModule], point_m: Sequence[float]) -> tuple[str, ...]:
    """Names of the modules whose boxes contain a point (two on a shared face)."""
    return tuple(name for name, m in modules.items() if m.contains(point_m))
