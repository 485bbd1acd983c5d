"""End-to-end tests of ``semiactive synth``."""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from experiments.cli import main

QUARTER_CAR = Path(__file__).resolve().parents[1] / "synthesis" / "designs" / "quarter_car.yaml"

requires_hinfsyn = pytest.mark.skipif(importlib.util.find_spec("synthesis.hinfsyn") is None,
                                      reason="synthesis.hinfsyn is not available")


@requires_hinfsyn
@pytest.mark.parametrize("extension", [".json", ".mat"])
def test_synth_writes_a_controller_that_loads(tmp_path, capsys, extension):
    from synthesis.design import build_generalized_plant, load_design
    from synthesis.export import load_controller

    output = tmp_path / f"K{extension}"
    assert main(["synth", str(QUARTER_CAR), "-o", str(output)]) == 0
    printed = capsys.readouterr().out
    for label in ("gamma_opt", "gamma", "certified", "controller", "fastest pole", "time", "wrote"):
        assert label in printed
    record = load_controller(output)
    assert record.input_names == ("x_def", "v_def") and record.output_names == ("u",)
    assert record.weights_sha256 == hashlib.sha256(QUARTER_CAR.read_bytes()).hexdigest()
    assert record.c_nom == yaml.safe_load(QUARTER_CAR.read_text())["nominal_damping"]  # the file's c_nom
    # Independent check of what was written: the closed loop with the saved matrices
    # is stable and its norm (slycot AB13DD) is the certified norm printed and saved.
    g = build_generalized_plant(load_design(QUARTER_CAR))
    K = control.ss(record.A, record.B, record.C, record.D)
    closed = g.P.lft(K, nu=g.ncon, ny=g.nmeas)
    assert np.all(closed.poles().real < 0)
    assert control.norm(closed, "inf") == pytest.approx(record.certified_norm, rel=1e-3)
    assert f"{record.certified_norm:.6g}" in printed


def test_synth_bad_weights_file_exits_2_with_field_path_and_writes_nothing(tmp_path, capsys):
    data = yaml.safe_load(QUARTER_CAR.read_text())
    data["performance"][3]["weight"]["makeweight"]["dcgain"] = "cheap"
    weights = tmp_path / "bad.yaml"
    weights.write_text(yaml.safe_dump(data))
    output = tmp_path / "K.json"
    assert main(["synth", str(weights), "-o", str(output)]) == 2
    error = capsys.readouterr().err
    assert "performance[3].weight.makeweight.dcgain" in error and str(weights) in error
    assert list(tmp_path.iterdir()) == [weights]


def test_synth_keeps_an_existing_output_on_error(tmp_path, capsys):
    weights = tmp_path / "bad.yaml"
    weights.write_text("plant: {kind: quarter_car}\nnominal_damping: 5000\n")
    output = tmp_path / "K.json"
    output.write_text("previous controller")
    assert main(["synth", str(weights), "-o", str(output)]) == 2
    assert "disturbances" in capsys.readouterr().err
    assert output.read_text() == "previous controller"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["K.json", "bad.yaml"]


@pytest.mark.parametrize("output, message", [("K.txt", "extension"), ("missing_folder/K.json", "does not exist")])
def test_synth_bad_output_path_exits_2_before_solving(tmp_path, capsys, output, message):
    assert main(["synth", str(QUARTER_CAR), "-o", str(tmp_path / output)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_synth_missing_weights_file_exits_2(tmp_path, capsys):
    assert main(["synth", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_synth_accepts_the_name_of_a_shipped_design(tmp_path, capsys, monkeypatch):
    from synthesis.design import shipped_design, shipped_designs

    assert {"quarter_car", "six_axle"} <= set(shipped_designs())
    assert shipped_design("quarter_car") == QUARTER_CAR
    with pytest.raises(ValueError, match="quarter_car"):
        shipped_design("bicycle")
    monkeypatch.chdir(tmp_path)  # no file called quarter_car here
    if importlib.util.find_spec("synthesis.hinfsyn") is None:
        pytest.skip("synthesis.hinfsyn is not available")
    assert main(["synth", "quarter_car"]) == 0
    assert str(QUARTER_CAR) in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []   # no -o: nothing written


@requires_hinfsyn
def test_synth_prints_every_channel_of_a_mixed_design(capsys):
    """A mixed design's "gamma" is the H-inf norm of its whole closed loop, not an objective: each
    channel of quarter_car_mixed.yaml (an H2 objective, an H-inf bound of 0.2162) is printed with its
    certified norm, within its LMI level and the H-inf one within the file's bound."""
    import re

    assert main(["synth", "quarter_car_mixed"]) == 0
    printed = capsys.readouterr().out
    assert "whole closed loop" in printed
    channels = dict(re.findall(r"^channel (\w+) +(.*)$", printed, flags=re.M))
    assert set(channels) == {"h2", "hinf"}
    for text in channels.values():
        certified, level = map(float, re.search(r"certified ([\d.e+-]+) <= LMI level ([\d.e+-]+)", text).groups())
        assert certified <= level * (1 + 1e-3)
    certified = float(re.search(r"certified ([\d.e+-]+)", channels["hinf"]).group(1))
    assert "bound 0.2162" in channels["hinf"] and certified <= 0.2162 * (1 + 1e-3)
