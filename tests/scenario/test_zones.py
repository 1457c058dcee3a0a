"""NASA zone files: unordered corners, keep-in vs keep-out, malformed files refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rattle6d.exceptions import ScenarioError
from rattle6d.scenario import load_scenario
from rattle6d.world import load_zone_file

ZONES = Path(__file__).resolve().parents[2] / "scenarios" / "zones"


def test_shipped_zone_files():
    keep_in = load_zone_file(ZONES / "iss_keepin.json")
    keep_out = load_zone_file(ZONES / "iss_keepout.json")
    assert keep_in.safe and not keep_out.safe
    assert len(keep_in.boxes) == 26 and len(keep_out.boxes) == 8
    assert keep_in.name == "ISS_US_FREEDOM"
    jpm = keep_in.boxes[6]  # NASA zone data: the JPM keep-in box
    assert jpm.min_m == pytest.approx((9.8594838, -9.2364698, 3.7831272))
    assert jpm.max_m == pytest.approx((11.9950038, -2.7531998, 5.9180472))
    for box in keep_in.boxes + keep_out.boxes:
        assert all(a < b for a, b in zip(box.min_m, box.max_m, strict=True))


def test_unordered_corners_are_sorted(tmp_path):
    path = tmp_path / "zones.json"
    path.write_text(
        json.dumps(
            {
                "safe": False,
                "name": "t",
                "sequence": [
                    [1.0, 5.0, -1.0, 0.0, 2.0, 3.0],  # x and y swapped, z ordered
                    [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                ],
            }
        )
    )
    zf = load_zone_file(path)
    assert zf.boxes[0].min_m == (0.0, 2.0, -1.0)
    assert zf.boxes[0].max_m == (1.0, 5.0, 3.0)
    assert zf.boxes[1].center_m == (0.5, 0.5, 0.5)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("not json", "not a readable JSON zone file"),
        (json.dumps({"sequence": []}), "must hold 'sequence'"),
        (json.dumps({"safe": True, "sequence": [[0, 0, 0, 1, 1]]}), "sequence[0] must be 6 finite"),
        (
            json.dumps({"safe": True, "sequence": [[0, 0, 0, 1, 0, 1]]}),
            "sequence[0] is a degenerate",
        ),
    ],
)
def test_malformed_zone_files(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ScenarioError) as err:
        load_zone_file(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value)


def test_zone_file_path_is_relative_to_the_scenario(tmp_path):
    sub = tmp_path / "deep"
    sub.mkdir()
    (sub / "z.json").write_text(
        json.dumps(
            {
                "safe": True,
                "sequence": [[2.0, 2.0, 2.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 4.0, 1.0, 1.0]],
            }
        )
    )
    (sub / "s.toml").write_text("""
mode = "iss"
[start]
position_m = [0.5, 0.5, 0.5]
[goal]
position_m = [3.5, 0.5, 0.5]
[world]
zone_files = ["z.json"]
""")
    s = load_scenario(sub / "s.toml")
    assert len(s.world.keep_in) == 2 and s.world.keep_in[0].min_m == (0.0, 0.0, 0.0)
    assert s.world.point_in_keep_in((3.5, 0.5, 0.5))
    assert not s.world.point_in_keep_in((3.5, 1.5, 0.5))
