"""One definition per setting: the layers of a run are built from the scenario's own objects.

For every shipped scenario the component factory must hand each layer the
scenario's settings object itself (no copy, no mapping); every field must hold
the value the file states or the one default its class declares; and building
and starting a run must construct no settings object that has defaults (a second
default anywhere on the way would).
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rattle6d.loop.components import build_components, build_local_planner, filter_noise
from rattle6d.loop.local_step import LocalStep
from rattle6d.loop.rattle import RattleLoop
from rattle6d.model.limits import FLIGHT_MODES
from rattle6d.resources import scenarios_dir
from rattle6d.scenario import SECTIONS, load_scenario
from rattle6d.settings import Settings

SHIPPED = sorted(p.stem for p in scenarios_dir().glob("*.toml"))


def _settings_classes() -> list[type]:
    seen, todo = [], list(Settings.__subclasses__())
    while todo:
        cls = todo.pop()
        if cls not in seen:
            seen.append(cls)
            todo += cls.__subclasses__()
    return seen


def _has_defaults(cls: type) -> bool:
    return any(
        f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        for f in dataclasses.fields(cls)
    )


def _default(cls: type, name: str):
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    return f.default_factory() if f.default is dataclasses.MISSING else f.default


def _same(value, raw) -> bool:
    if isinstance(value, tuple) and isinstance(raw, list):
        return len(value) == len(raw) and all(_same(v, r) for v, r in zip(value, raw, strict=True))
    if isinstance(value, float) and isinstance(raw, int | float) and not isinstance(raw, bool):
        return value == float(raw)
    if isinstance(value, dict) and isinstance(raw, dict):
        return value.keys() == raw.keys() and all(_same(value[k], raw[k]) for k in raw)
    return value == raw


def _check_section(obj, raw: dict, cls: type, where: str, base=None) -> None:
    """Every field is what the file says or its class's single default."""
    for f in dataclasses.fields(cls):
        value = getattr(obj, f.name)
        if isinstance(value, Settings):
            nested = getattr(base, f.name) if base is not None else _default(cls, f.name)
            _check_section(value, raw.get(f.name, {}), type(value), f"{where}.{f.name}", nested)
            continue
        if f.name in raw:
            if f.name in ("payload_changes", "obstacle_events", "bounds_min_m", "bounds_max_m"):
                continue  # read by the scenario's own readers (paths, obstacles, 2-D points)
            assert _same(value, raw[f.name]), f"{where}.{f.name}: {value!r} != file {raw[f.name]!r}"
        else:
            expected = getattr(base, f.name) if base is not None else _default(cls, f.name)
            assert value == expected, f"{where}.{f.name}: {value!r} is not the default {expected!r}"


@pytest.mark.parametrize("name", SHIPPED)
def test_each_layer_runs_on_the_scenario_settings_or_the_single_default(name, monkeypatch):
    scenario = load_scenario(name)
    raw = tomllib.loads(Path(scenario.source).read_text())
    for key, cls in SECTIONS.items():
        base = None
        if key == "limits" and raw.get("limits", {}).get("flight_mode") in FLIGHT_MODES:
            fm = FLIGHT_MODES[raw["limits"]["flight_mode"]]
            base = dataclasses.replace(
                cls(),
                flight_mode=raw["limits"]["flight_mode"],
                velocity_mps=fm.velocity_mps,
                accel_mps2=fm.accel_mps2,
                angular_rate_radps=fm.angular_rate_radps,
            )
        _check_section(getattr(scenario, key), raw.get(key, {}), cls, key, base)

    # building a run and starting its loop constructs no settings object with defaults
    # (derived ones without defaults, the filter's NoiseModel, cannot hide a default)
    constructed: list[str] = []
    for cls in filter(_has_defaults, _settings_classes()):
        original = cls.__post_init__

        def spy(self, _original=original):
            constructed.append(type(self).__name__)
            _original(self)

        monkeypatch.setattr(cls, "__post_init__", spy)
    c = build_components(scenario, seed=0)
    loop = RattleLoop(c)
    local = LocalStep(
        scenario,
        c.global_planner,
        c.estimator,
        lambda gp: build_local_planner(scenario, c.robot, gp),
    )
    assert constructed == [], f"settings built on the way: {constructed}"
    monkeypatch.undo()

    # ... and every layer holds the scenario's own object
    assert c.simulator.settings is scenario.simulator and c.simulator.limits is scenario.limits
    assert c.estimator.settings is scenario.estimator
    assert c.estimator.noise == filter_noise(scenario.simulator, scenario.limits, scenario.mode)
    assert c.controller.settings is scenario.controller
    assert c.controller.limits is scenario.limits
    assert c.global_planner.settings is scenario.global_planner
    assert c.global_planner.limits is scenario.limits
    assert local.planner.settings is scenario.local_planner
    assert local.planner.limits is scenario.limits
    assert loop.scenario is scenario
    # the numbers that reach the solvers come from those objects
    np.testing.assert_array_equal(c.controller.u_max, scenario.limits.wrench_bound(scenario.mode))
    np.testing.assert_array_equal(local.planner.u_max, c.controller.u_max)
    np.testing.assert_array_equal(
        c.simulator.actuators.limits, scenario.limits.wrench_bound(scenario.mode)
    )
    assert c.controller.n == scenario.controller.horizon_steps
    assert local.planner.model.info_weight.tolist() == pytest.approx(
        (1 / scenario.mode.axis_values(*c.estimator.noise.twist_std) ** 2).tolist()
    )


def test_no_field_is_declared_without_its_range_or_twice_in_a_class():
    """Every settings field is declared with :func:`setting`; docstrings document each."""
    from rattle6d.settings import field_docs

    for cls in _settings_classes():
        docs = field_docs(cls)
        for f in dataclasses.fields(cls):
            assert "rattle6d" in f.metadata, f"{cls.__name__}.{f.name} is not declared by setting()"
            assert docs.get(f.name), f"{cls.__name__}.{f.name} has no description in the docstring"
