"""Subset simulation against a linear score whose tail is exact: P(aᵀu/|a| > β) = Φ(−β)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from fowt.analysis.subset import SubsetSettings, replay, run_many
from fowt.analysis.tails import check_reached
from fowt.analysis.scores import Score
from fowt.errors import FowtInputError


def linear_score(dimension: int, seed: int = 9):
    direction = np.random.default_rng(seed).standard_normal(dimension)
    direction /= np.linalg.norm(direction)
    return lambda u: u @ direction


@pytest.fixture(scope="module")
def many_runs():
    """60 independent runs to 1e-6 in 200 dimensions (about 10 s)."""
    settings = SubsetSettings(p0=0.1, n_per_level=1000, target_probability=1e-6, seed=3)
    return settings, run_many(settings, 200, linear_score(200), range(60))


@pytest.mark.parametrize("probability", [1e-2, 1e-4, 1e-6])
def test_estimates_are_unbiased_within_their_stated_cov(many_runs, probability):
    _, runs = many_runs
    beta = norm.isf(probability)
    estimates = np.array([run.ccdf(beta)[0][0] for run in runs])
    stated = np.array([run.ccdf(beta)[1][0] for run in runs])
    standard_error = probability * float(np.mean(stated)) / math.sqrt(len(runs))
    assert abs(estimates.mean() - probability) < 3.0 * standard_error


@pytest.mark.parametrize("probability", [1e-4, 1e-6])
def test_stated_cov_matches_the_spread_of_runs(many_runs, probability):
    _, runs = many_runs
    beta = norm.isf(probability)
    estimates = np.array([run.ccdf(beta)[0][0] for run in runs])
    stated = float(np.sqrt(np.mean([run.ccdf(beta)[1][0] ** 2 for run in runs])))
    spread = estimates.std(ddof=1) / estimates.mean()
    assert 1 / 1.5 < spread / stated < 1.5


def test_thresholds_sit_at_the_exact_quantiles(many_runs):
    settings, runs = many_runs
    for j in range(6):
        mean_threshold = np.mean([run.levels[j].threshold for run in runs])
        assert mean_threshold == pytest.approx(norm.isf(settings.p0 ** (j + 1)), abs=0.06)


def test_acceptance_is_steered_into_its_band(many_runs):
    _, runs = many_runs
    for j in range(1, 6):
        assert 0.25 < np.mean([run.levels[j].acceptance for run in runs]) < 0.55


def test_cost_is_what_the_settings_say(many_runs):
    settings, runs = many_runs
    assert all(run.evaluations == settings.runs_needed() == 1000 + 5 * 900 for run in runs)
    assert all(run.stopped == "target" for run in runs)


def test_the_full_dimension_is_unbiased_and_replays_bit_for_bit():
    dimension = 80_400
    settings = SubsetSettings(p0=0.1, n_per_level=500, target_probability=1e-4, seed=11)
    runs = run_many(settings, dimension, linear_score(dimension), range(8))
    beta = norm.isf(1e-4)
    estimates = np.array([run.ccdf(beta)[0][0] for run in runs])
    stated = float(np.mean([run.ccdf(beta)[1][0] for run in runs]))
    assert abs(estimates.mean() - 1e-4) < 3.0 * 1e-4 * stated / math.sqrt(len(runs))
    run = runs[2]
    for lineage, inputs in zip(run.tail_lineages[:3], run.tail_inputs[:3]):
        np.testing.assert_array_equal(replay(lineage, settings.seed, run.run, run.step_scales, dimension), inputs)


def test_a_run_is_the_same_whatever_runs_go_with_it():
    settings = SubsetSettings(p0=0.2, n_per_level=100, target_probability=1e-3, seed=5)
    score = linear_score(50)
    together = run_many(settings, 50, score, [0, 1, 2])
    alone = run_many(settings, 50, score, [1])
    assert [level.threshold for level in together[1].levels] == [level.threshold for level in alone[0].levels]
    np.testing.assert_array_equal(together[1].tail_inputs, alone[0].tail_inputs)
    assert [level.threshold for level in together[0].levels] != [level.threshold for level in together[1].levels]


def test_a_stop_level_ends_at_that_level():
    settings = SubsetSettings(p0=0.1, n_per_level=500, target_probability=None, stop_level=3.0, seed=1)
    runs = run_many(settings, 40, linear_score(40), range(20))
    assert all(run.stopped == "stop_level" and run.levels[-1].threshold == 3.0 for run in runs)
    estimates = np.array([run.ccdf(3.0)[0][0] for run in runs])
    assert estimates.mean() == pytest.approx(norm.sf(3.0), rel=0.25)


def test_a_score_that_saturates_stalls_with_one_line():
    settings = SubsetSettings(p0=0.1, n_per_level=100, target_probability=1e-6, seed=0)
    runs = run_many(settings, 10, lambda u: np.minimum(u[:, 0], 0.5), [0])
    assert runs[0].stopped == "stalled"
    with pytest.raises(FowtInputError, match=r"^score max_surge: run 0 stalled at level 0.5 m"):
        check_reached(runs, settings, Score.parse("max_surge"))


def test_too_few_levels_for_the_target_is_one_line():
    settings = SubsetSettings(p0=0.1, n_per_level=100, target_probability=1e-6, max_levels=2, seed=0)
    runs = run_many(settings, 10, linear_score(10), [0])
    with pytest.raises(FowtInputError, match=r"^max_levels: 2 levels reached .* but not the target probability 1e-06"):
        check_reached(runs, settings, Score.parse("max_surge"))


@pytest.mark.parametrize("changes, message", [
    ({"p0": 0.7}, r"^p0: 0.7 is not allowed; use 1/k for a whole k >= 2"),
    ({"p0": 0.0}, r"^p0: 0.0 is not allowed"),
    ({"p0": 0.15}, r"^p0: 0.15 is not allowed; use 1/k"),
    ({"p0": 0.2, "n_per_level": 1002}, r"^n_per_level: 1002 is not allowed with p0 0.2; use a multiple of 5 .* e.g. 1000"),
    ({"n_per_level": 3}, r"^n_per_level: 3 is not allowed; use an integer >= 4"),
    ({"target_probability": 2.0}, r"^target_probability: 2.0 is not allowed"),
    ({"target_probability": None}, r"^target_probability: none given and no stop_level"),
])
def test_bad_settings_are_one_line(changes, message):
    with pytest.raises(FowtInputError, match=message):
        SubsetSettings(**changes)


def test_a_tail_of_divergences_stops_and_is_estimated():
    from fowt.analysis.tails import diverged_probability

    settings = SubsetSettings(p0=0.1, n_per_level=500, target_probability=1e-6, seed=2)
    linear = linear_score(30)
    runs = run_many(settings, 30, lambda u: np.where(linear(u) > 2.5, np.inf, linear(u)), range(40))
    assert {run.stopped for run in runs} == {"diverged"}
    check_reached(runs, settings, Score.parse("max_surge"))
    estimate = diverged_probability(runs)
    assert estimate["probability"] == pytest.approx(norm.sf(2.5), rel=0.25)
    assert estimate["lower"] < norm.sf(2.5) < estimate["upper"] and estimate["runs_with"] == 40
