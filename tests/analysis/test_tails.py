"""Tails on the model: the stored samples re-simulate bit for bit, the command's outputs and errors."""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pandas as pd
import pytest

from fowt import store
from fowt.analysis.scores import Score
from fowt.analysis.subset import SubsetSettings
from fowt.analysis.tail_attribution import verdict
from fowt.analysis.tail_dataset import score_view, scores_of, stored_inputs
from fowt.analysis.tails import TailModel, brute_force_ccdf, combine, lognormal_interval
from fowt.cli import main
from fowt.inputs.environment import Environment
from fowt.model.physics import preset
from fowt.model.rotor import bundled_rotor_table
from fowt.model.run import RunSettings

GRID = ["--duration", "40", "--spin-up", "10"]
SMALL = ["--target", "1e-2", "--p0", "0.25", "--n-per-level", "16", "--runs", "2", "--quiet", *GRID]


@pytest.fixture(scope="module")
def tails_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("tails")
    assert main(["tails", "--score", "max_surge", "--score", "min_heave", *SMALL, "--out", str(out)]) == 0
    return out


def test_the_command_writes_one_row_per_level(tails_dir):
    rows = list(csv.DictReader((tails_dir / "tails.csv").open()))
    assert {"level", "probability", "cov", "lower", "upper"} <= set(rows[0])
    for name in ("max_surge", "min_heave"):
        levels = [row for row in rows if row["score"] == name]
        assert [int(row["step"]) for row in levels] == [0, 1, 2, 3]
        probabilities = [float(row["probability"]) for row in levels]
        assert probabilities == sorted(probabilities, reverse=True)
        assert all(float(r["lower"]) <= float(r["probability"]) <= float(r["upper"]) for r in levels)
    heave = [float(row["level"]) for row in rows if row["score"] == "min_heave"]
    assert heave == sorted(heave, reverse=True), "a minimum's levels fall as they get rarer"
    assert (tails_dir / "tails.png").stat().st_size > 20_000
    attribution = pd.read_csv(tails_dir / "tails_attribution.csv")
    assert set(attribution["verdict"]) <= {"wind", "waves", "both together", "undetermined"}


def test_a_stored_sample_re_simulates_to_its_stored_score_bit_for_bit(tails_dir):
    tails = store.open_store(tails_dir / "tails.zarr")
    assert scores_of(tails) == ["max_surge", "min_heave"]
    model = TailModel(preset("paper"), Environment(), RunSettings(40.0, 10.0, 0.05, 0.5), bundled_rotor_table())
    for name in scores_of(tails):
        one = score_view(tails, name)
        last = int(one.sizes["sample"]) - 1
        for sample in (0, last):
            inputs = stored_inputs(tails, name, sample)
            value = Score.parse(name).values(model.simulate(inputs[None, :]))[0]
            assert value == one["sample_value"].values[sample]


def test_existing_outputs_are_not_replaced_without_overwrite(tails_dir, capsys):
    before = (tails_dir / "tails.csv").read_bytes()
    assert main(["tails", "--score", "max_surge", *SMALL, "--out", str(tails_dir)]) == 2
    assert capsys.readouterr().err.strip().endswith("exists; replacing an output must be asked for (--overwrite)")
    assert (tails_dir / "tails.csv").read_bytes() == before


@pytest.mark.parametrize("args, message", [
    (["--score", "max_nothing"], r"--score: 'max_nothing' is not allowed; use <sense>_<variable>"),
    (["--p0", "0.6"], r"--p0: 0.6 is not allowed; use a number > 0 and <= 0.5"),
    (["--p0", "0.3"], r"--p0: 0.3 is not allowed; use 1/k"),
    (["--budget", "100"], r"--budget: 100 is not allowed; the runs need"),
    (["--level", "1000", "--max-levels", "2"], r"max_levels: 2 levels reached .* but not the stop level 1000 m"),
])
def test_bad_input_is_one_line(tmp_path, capsys, args, message):
    base = ["tails", "--score", "max_surge", "--p0", "0.25", "--n-per-level", "16", "--runs", "1", "--quiet", *GRID]
    assert main([*base, *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("fowt tails: error: ") and not any("Traceback" in line for line in err)
    assert re.search(message, err[-1]), err[-1]
    assert not (tmp_path / "out" / "tails.csv").exists()


def test_an_interrupted_run_writes_nothing(tmp_path, monkeypatch, capsys):
    calls = {"n": 0}
    original = TailModel.simulate

    def interrupted(self, inputs):
        calls["n"] += 1
        if calls["n"] > 2:
            raise KeyboardInterrupt
        return original(self, inputs)

    monkeypatch.setattr(TailModel, "simulate", interrupted)
    assert main(["tails", "--score", "max_surge", *SMALL, "--out", str(tmp_path)]) == 130
    assert "interrupted; nothing partial was written" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_runs_combine_with_the_larger_of_stated_and_spread():
    class Run:
        def __init__(self, p, cov):
            self.p, self.cov = p, cov

        def ccdf(self, y):
            return np.full(np.size(y), self.p), np.full(np.size(y), self.cov)

    combined = combine([Run(1e-4, 0.3), Run(1e-4, 0.3), Run(1e-4, 0.3)], np.array([1.0]))
    assert combined["cov"][0] == pytest.approx(0.3 / math.sqrt(3))
    assert combined["cov_spread"][0] == 0.0
    low, high = lognormal_interval(np.array([1e-4]), np.array([0.3 / math.sqrt(3)]))
    assert combined["lower"][0] == pytest.approx(low[0]) and combined["upper"][0] == pytest.approx(high[0])
    spread = combine([Run(1e-4, 0.01), Run(3e-4, 0.01)], np.array([1.0]))
    assert spread["cov_spread"][0] > spread["cov"][0]
    assert spread["lower"][0] == pytest.approx(lognormal_interval(spread["probability"], spread["cov_spread"])[0][0])


def test_brute_force_ccdf_counts_and_brackets():
    values = np.arange(1.0, 101.0)
    table = brute_force_ccdf(values, Score.parse("max_surge"), np.array([50.5, 100.0]))
    assert list(table["count"]) == [50, 0]
    assert table["lower"][0] < 0.5 < table["upper"][0] and table["upper"][1] == pytest.approx(0.0362, abs=1e-3)
    minima = brute_force_ccdf(-values, Score.parse("min_heave"), np.array([-50.5]))
    assert list(minima["count"]) == [50]


@pytest.mark.parametrize("wind, waves, expected", [
    ((0.7, 0.95), (0.0, 0.1), "wind"),
    ((0.0, 0.1), (0.6, 0.9), "waves"),
    ((0.0, 0.2), (0.05, 0.3), "both together"),
    ((0.3, 0.8), (0.2, 0.6), "undetermined"),
])
def test_verdicts(wind, waves, expected):
    assert verdict(wind, waves) == expected


def test_the_model_score_is_the_trajectory_s_extreme():
    model = TailModel(preset("paper"), Environment(), RunSettings(40.0, 10.0, 0.05, 0.5), bundled_rotor_table())
    inputs = np.random.default_rng(4).standard_normal((3, model.space.dimension))
    ds = model.simulate(inputs)
    g = model.score_function(Score.parse("min_heave"))(inputs)
    np.testing.assert_array_equal(g, -ds["heave"].values.min(axis=1))
    assert SubsetSettings().n_chains == 128
