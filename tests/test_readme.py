"""The README's Quick start is what CI runs, and its figures come from the code."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def quick_start_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start.*?```bash\n(.*?)```", text, re.S).group(1)
    return [ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#")]


def test_readme_opens_with_install_and_run_then_install_and_test():
    first, second = quick_start_commands()
    assert "pip install -e ." in first and "rattle6d run scenarios/" in first
    assert 'pip install -e ".[test]"' in second and "pytest" in second
    text = (ROOT / "README.md").read_text()
    assert text.index("## Quick start") < text.index("## Architecture")


def test_ci_runs_the_readme_commands_verbatim():
    script = (ROOT / ".ci" / "run").read_text()
    lines = subprocess.run(
        ["bash", "-c", 'source <(grep "^readme_step" .ci/run); readme_step 1; readme_step 2'],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    assert lines == quick_start_commands()
    assert 'bash -euo pipefail -c "$step1"' in script
    assert 'bash -euo pipefail -c "$step2"' in script


def test_readme_paper_table_matches_the_stored_comparison():
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    from reproduce_paper import RESULT, readme_block, render

    data = __import__("json").loads(RESULT.read_text())
    assert readme_block((ROOT / "README.md").read_text()) == render(data)
    assert len(data["info_aware"]) == len(data["nominal"]) == len(data["seeds"]) >= 10


def test_readme_python_api_runs_as_written(tmp_path, monkeypatch):
    """The Python snippet, on the short scenario, writes the files `rattle6d run` writes."""
    text = (ROOT / "README.md").read_text()
    code = re.search(r"## Python API.*?```python\n(.*?)```", text, re.S).group(1)
    assert '"granite_payload"' in code and '"runs/demo"' in code
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(code.replace('"granite_payload"', '"granite_short"'), namespace)
    result = namespace["result"]
    assert result.status == "reached"
    assert namespace["scenario"].local_planner.gamma.gamma0 == 5
    for name in ("summary.json", "log.npz"):
        assert (tmp_path / "runs" / "demo" / name).stat().st_size > 0
    assert abs(namespace["robot"].parameters.as_dict()["m"] - 31.368) < 1e-9


def test_readme_iss_routes_table_matches_the_stored_benchmark():
    import json
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    from bench_iss_routes import RESULT, readme_block, render

    data = json.loads(RESULT.read_text())
    assert readme_block((ROOT / "README.md").read_text()) == render(data)
    modes = data["args"]["modes"]
    assert len(data["rows"]) == len(data["routes"]) * len(modes) and len(data["routes"]) >= 6


def test_readme_study_tables_match_the_stored_study():
    """The information study's README block is rendered from its stored results."""
    import json
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    import study_render
    from study_information import RESULT

    data = json.loads(RESULT.read_text())
    text = (ROOT / "README.md").read_text()
    assert study_render.readme_block(text) == study_render.render(data)
    assert len(data["granite"]["seeds"]) >= 20 and len(data["iss"]["seeds"]) >= 10
    scenarios = {c["scenario"] for c in data["granite"]["cells"]}
    assert scenarios == {"granite_payload", "granite_instrument"}
    noises = {c["noise_mps"] for c in data["granite"]["cells"]}
    assert noises == {0.001, 0.002, 0.005, 0.01}
    assert len(data["iss"]["scenarios"]) >= 3
