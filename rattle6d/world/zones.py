"""Import of NASA Astrobee zone files (keep-in / keep-out boxes in the ISS frame).

The format is the JSON of ``astrobee/resources/*.json``: an object with a
``sequence`` of boxes, each ``[x1, y1, z1, x2, y2, z2]`` two opposite corners
(not always ordered min/max) and ``safe`` (``true``: keep-in, ``false``:
keep-out).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from rattle6d.exceptions import ScenarioError
from rattle6d.world.geometry import AlignedBox


@dataclass(frozen=True)
class ZoneFile:
    """Boxes of one zone file.

    Attributes:
        path: File read.
        name: The file's ``name`` field.
        safe: ``True`` for a keep-in set, ``False`` for keep-out.
        boxes: Boxes with ordered corners.
    """

    path: Path
    name: str
    safe: bool
    boxes: tuple[AlignedBox, ...]


def load_zone_file(path: Path | str) -> ZoneFile:
    """Read a NASA zone file.

    Args:
        path: JSON file.

    Returns:
        The boxes, corners ordered.

    Raises:
        ScenarioError: Missing file, bad JSON, or a malformed / degenerate box.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: zone file not found") from None
    except (OSError, json.JSONDecodeError) as err:
        raise ScenarioError(f"{path}: not a readable JSON zone file ({err})") from None
    if (
        not isinstance(data, dict)
        or not isinstance(data.get("sequence"), list)
        or not isinstance(data.get("safe"), bool)
    ):
        raise ScenarioError(
            f"{path}: a zone file must hold 'sequence' (list of boxes) and 'safe' (true or false)"
        )
    boxes = []
    for i, entry in enumerate(data["sequence"]):
        if (
            not isinstance(entry, list)
            or len(entry) != 6
            or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in entry
            )
        ):
            raise ScenarioError(
                f"{path}: sequence[{i}] must be 6 finite numbers "
                f"[x1, y1, z1, x2, y2, z2], got {entry!r}"
            )
        box = AlignedBox.from_corners(tuple(entry[:3]), tuple(entry[3:]))
        if min(box.size_m) <= 0.0:
            raise ScenarioError(
                f"{path}: sequence[{i}] is a degenerate box (zero size), got {entry!r}"
            )
        boxes.append(box)
    return ZoneFile(
        path=path, name=str(data.get("name", "")), safe=data["safe"], boxes=tuple(boxes)
    )
