import json
from pathlib import Path

import numpy as np
import pytest

from rattle6d.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_model_json_gives_the_composite_of_the_granite_scenario(capsys):
    assert main(["model", str(ROOT / "scenarios" / "granite_payload.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"mass", "com", "inertia_com", "dynamic_parameters"}
    assert out["mass"] == pytest.approx(31.368, abs=5e-4)
    assert round(out["com"][1], 3) == -0.115
    inertia = np.array(out["inertia_com"])
    assert inertia.shape == (3, 3) and np.allclose(inertia, inertia.T)
    pi_ = out["dynamic_parameters"]
    assert len(pi_) == 10 and pi_[0] == pytest.approx(out["mass"])
    assert pi_[2] == pytest.approx(out["mass"] * out["com"][1])
    # Izz about CM0 = Izz about the CoM + m (cx^2 + cy^2)
    assert pi_[9] == pytest.approx(
        inertia[2, 2] + out["mass"] * (out["com"][0] ** 2 + out["com"][1] ** 2)
    )


def test_model_text_output_and_bad_file(capsys, tmp_path):
    assert main(["model", str(ROOT / "scenarios" / "iss_jpm_cargo.toml")]) == 0
    assert "mass            15.27" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text("mode = 'granite'\n[robot]\nurdf = 'missing.urdf'\n")
    assert main(["model", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.toml" in err[0]
