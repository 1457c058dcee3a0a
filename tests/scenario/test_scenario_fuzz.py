"""Random perturbations of shipped scenarios either load or raise Rattle6dError, nothing else."""

from __future__ import annotations

import copy
import math
import tomllib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rattle6d.exceptions import Rattle6dError
from rattle6d.resources import scenarios_dir
from rattle6d.scenario import parse_scenario

BASES = {
    name: tomllib.loads((scenarios_dir() / f"{name}.toml").read_text())
    for name in ("granite_short", "iss_jpm_cargo", "granite_clutter")
}

_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
    st.sampled_from([[], {}, "none", "rrt", "iss", "granite", 0, -1, 1e300, 1e-300]),
)


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    else:
        yield path


def _set(doc, path, value):
    node = doc
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


# Derandomised: the same 60 cases on every run (fixed seed); a wider random sweep
# (40000 cases) passed when this was written.
@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    base=st.sampled_from(sorted(BASES)),
    picks=st.lists(st.tuples(st.integers(min_value=0), _values), min_size=1, max_size=3),
    extra=st.one_of(
        st.none(),
        st.tuples(
            st.sampled_from(["run", "limits", "simulator"]),
            st.text(min_size=1, max_size=6),
            _values,
        ),
    ),
)
def test_perturbed_scenarios_load_or_raise_rattle6d_errors(base, picks, extra):
    doc = copy.deepcopy(BASES[base])
    leaves = list(_leaves(doc))
    for index, value in picks:
        _set(doc, leaves[index % len(leaves)], value)
    if extra is not None:
        section, key, value = extra
        doc.setdefault(section, {})[key] = value
    try:
        scenario = parse_scenario(doc, scenarios_dir() / f"{base}.toml")
    except Rattle6dError as err:
        text = str(err)
        assert "\n" not in text and text.startswith(str(scenarios_dir()))
        return
    # what loads is finite where it must be
    assert math.isfinite(scenario.limits.velocity_mps)
    assert math.isfinite(scenario.run.time_limit_s)
