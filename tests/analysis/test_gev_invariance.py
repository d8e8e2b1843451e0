"""GEV fits do not depend on the units or origin of the data, their bootstrap refits converge, and
an independent maximisation of the same likelihood agrees (fowt.analysis.extremes.fit_gev,
fowt.analysis.resampling.fit_gev_weighted)."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from scipy import optimize, stats

from fowt.analysis import extremes
from fowt.analysis.resampling import fit_gev_weighted, standardisation
from fowt.errors import FowtInputError

#: Units from mm-scale to 10 MN-scale loads; offsets both signs, and one far from the data's scale.
FACTORS = (1e-3, 1.0, 1e3, 1e5, 1e7)
OFFSETS = (0.0, -12.5, 3.0e4)
PERIODS = (10.0, 100.0, 1000.0, 10000.0)


def random_sample(rng: np.random.Generator) -> np.ndarray:
    """A sample of 30–500 GEV maxima, ξ in −0.3…0.3, at some arbitrary location and scale."""
    n = int(rng.integers(30, 501))
    xi = rng.uniform(-0.3, 0.3)
    return stats.genextreme.rvs(-xi, loc=rng.uniform(-5, 5), scale=rng.uniform(0.2, 3.0), size=n, random_state=rng)


def assert_transformed(fit: dict, reference: dict, a: float, b: float, *, with_intervals: bool = False) -> None:
    """``fit`` (of a·x + b) is ``reference`` (of x) carried over: ξ the same, locations a·v + b, scales a·v.

    Locations are compared after mapping back, (v − b)/a, relative to the reference's scale, so an
    offset that brings a location near 0 does not make the comparison absolute."""
    scale = reference["scale"]

    def back(v: float) -> float:
        return (v - b) / a

    assert fit["shape_xi"] == pytest.approx(reference["shape_xi"], abs=1e-6)
    assert fit["scale"] / a == pytest.approx(scale, rel=1e-6)
    assert back(fit["loc"]) == pytest.approx(reference["loc"], rel=1e-6, abs=1e-6 * scale)
    for period, level in reference["return_levels"].items():
        assert back(fit["return_levels"][period]) == pytest.approx(level, rel=1e-6, abs=1e-6 * scale)
    if with_intervals:
        for name in ("shape_xi", "shape_c"):
            np.testing.assert_allclose(fit["ci"][name], reference["ci"][name], rtol=0, atol=1e-6)
        np.testing.assert_allclose(np.asarray(fit["ci"]["scale"]) / a, reference["ci"]["scale"], rtol=1e-6)
        for period, interval in reference["return_level_ci"].items():
            np.testing.assert_allclose([back(v) for v in fit["return_level_ci"][period]], interval, rtol=1e-6,
                                       atol=1e-6 * scale)


# -- the defect -----------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [1e3, 1e5])
def test_scaled_gumbel_maxima_give_the_same_shape(factor):
    # SciPy's genextreme.fit from its default start gave ξ ≈ 6 (× 1e3) and ξ ≈ 10 (× 1e5) on such
    # maxima, with every bootstrap refit failing or copying the estimate (intervals of zero width)
    x = np.random.default_rng(1).gumbel(3.0, 0.5, size=60)
    unit = extremes.fit_gev(x, n_boot=200)
    scaled = extremes.fit_gev(factor * x, n_boot=200)
    assert abs(unit["shape_xi"]) < 0.3  # Gumbel maxima: ξ = 0 within its sampling error at n = 60
    assert_transformed(scaled, unit, factor, 0.0, with_intervals=True)
    low, high = scaled["return_level_ci"][100.0]
    assert low < scaled["return_levels"][100.0] < high and high - low > 0.1 * factor
    assert scaled["n_boot_ok"] == 200 and scaled["note"] == ""


# -- invariance ----------------------------------------------------------------------------------


def test_fits_are_invariant_to_units_and_offsets():
    rng = np.random.default_rng(2024)
    for _ in range(30):
        x = random_sample(rng)
        reference = extremes.fit_gev(x, n_boot=0, return_periods=PERIODS)
        for a in FACTORS:
            for b in OFFSETS:
                assert_transformed(extremes.fit_gev(a * x + b, n_boot=0, return_periods=PERIODS), reference, a, b)


def test_minima_fits_are_invariant_too():
    rng = np.random.default_rng(8)
    for _ in range(5):
        x = -random_sample(rng)
        reference = extremes.fit_gev(x, n_boot=0, kind="min")
        for a in FACTORS:
            assert_transformed(extremes.fit_gev(a * x - 40.0, n_boot=0, kind="min"), reference, a, -40.0)


def test_bootstrap_intervals_are_invariant_to_units_and_offsets():
    rng = np.random.default_rng(77)
    for _ in range(3):
        x = random_sample(rng)
        reference = extremes.fit_gev(x, n_boot=100, seed=5)
        for a in (1e-3, 1e5, 1e7):
            assert_transformed(extremes.fit_gev(a * x + 2.0e3, n_boot=100, seed=5), reference, a, 2.0e3,
                               with_intervals=True)


def test_weighted_refits_are_invariant_to_units_and_offsets():
    rng = np.random.default_rng(31)
    x = random_sample(rng)
    counts = np.stack([np.bincount(rng.integers(0, x.size, x.size), minlength=x.size) for _ in range(50)])
    start = extremes._mle(x)
    reference = fit_gev_weighted(x, counts, start)
    assert np.isfinite(reference).all()
    for a in FACTORS:
        for b in OFFSETS:
            scaled = fit_gev_weighted(a * x + b, counts, (start[0], a * start[1] + b, a * start[2]))
            np.testing.assert_allclose(scaled[:, 0], reference[:, 0], rtol=0, atol=1e-6)
            np.testing.assert_allclose((scaled[:, 1] - b) / a, reference[:, 1], rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(scaled[:, 2] / a, reference[:, 2], rtol=1e-6)


def test_standardisation_moves_with_the_data():
    x = np.random.default_rng(0).gumbel(2.0, 0.7, size=101)
    centre, spread = standardisation(x)
    moved = standardisation(1e5 * x - 3.0)
    assert moved[0] == pytest.approx(1e5 * centre - 3.0, rel=1e-12)
    assert moved[1] == pytest.approx(1e5 * spread, rel=1e-12)


# -- convergence and how its failures are reported ------------------------------------------------


def test_bootstrap_refits_converge_on_well_behaved_maxima():
    rng = np.random.default_rng(99)
    converged, drawn = 0, 0
    for n in (60, 100, 200, 500):
        for xi in (-0.3, -0.1, 0.0, 0.1, 0.3):
            x = stats.genextreme.rvs(-xi, loc=4.0, scale=0.8, size=n, random_state=rng)
            fit = extremes.fit_gev(x, n_boot=200, seed=n)
            converged, drawn = converged + fit["n_boot_ok"], drawn + fit["n_boot"]
            assert fit["n_boot_ok"] >= 0.95 * fit["n_boot"], (n, xi, fit["n_boot_ok"])
    assert converged >= 0.99 * drawn, converged / drawn


def test_refits_that_do_not_converge_are_counted_in_the_note_and_logged(caplog):
    # 15 maxima of a sharply bounded distribution: many resamples have no likelihood maximum
    x = stats.genextreme.rvs(0.45, loc=5.0, scale=1.3, size=15, random_state=np.random.default_rng(40))
    with caplog.at_level(logging.WARNING, logger="fowt.analysis.extremes"):
        fit = extremes.fit_gev(x, n_boot=200, label="pitch")
    failed = 200 - fit["n_boot_ok"]
    assert 0 < failed < 200
    assert fit["note"] == f"bootstrap: {failed} of 200 refits did not converge and are left out of the intervals"
    assert extremes.gev_row("pitch", fit)["note"] == fit["note"]
    assert any("pitch" in r.getMessage() and fit["note"] in r.getMessage() for r in caplog.records)


def test_a_collapsed_bootstrap_gives_no_interval_and_says_so(monkeypatch, caplog):
    # refits that all return the full-sample estimate (the old failure on large units): no interval
    def copies_the_start(x, weights, start):
        return np.tile(np.asarray(start, dtype=np.float64), (weights.shape[0], 1))

    monkeypatch.setattr(extremes, "fit_gev_weighted", copies_the_start)
    x = np.random.default_rng(3).gumbel(3.0, 0.5, size=80)
    with caplog.at_level(logging.WARNING, logger="fowt.analysis.extremes"):
        fit = extremes.fit_gev(x, n_boot=50)
    assert all(np.isnan(v).all() for v in fit["ci"].values())
    assert all(np.isnan(v).all() for v in fit["return_level_ci"].values())
    assert fit["note"].startswith("bootstrap: the refits collapsed onto one value of shape_c, shape_xi, loc, scale")
    assert caplog.records and "collapsed" in caplog.records[0].getMessage()


def test_a_sample_without_a_likelihood_maximum_is_a_one_line_error():
    # density infinite at the upper end point (ξ = −3): the likelihood grows without bound there
    x = 1.0 - np.random.default_rng(6).uniform(size=200) ** 3
    with pytest.raises(FowtInputError) as info:
        extremes.fit_gev(x, n_boot=0)
    assert "\n" not in str(info.value) and str(info.value).startswith("gev: the likelihood has no regular maximum")


def test_well_behaved_fits_leave_the_note_empty():
    x = np.random.default_rng(12).gumbel(8.0, 1.5, size=300)
    assert extremes.fit_gev(x, n_boot=100)["note"] == ""


# -- an independent maximisation of the same likelihood -------------------------------------------

#: Samples like the study's channels: surge maxima (m), pitch maxima (degrees), tendon-tension DELs (N).
CHANNELS = {
    "surge": {"xi": 0.05, "loc": 9.0, "scale": 1.1, "n": 2000},
    "pitch": {"xi": -0.15, "loc": 2.6, "scale": 0.45, "n": 2000},
    "tendon_tension_del": {"xi": -0.1, "loc": 5.0e5, "scale": 6.0e4, "n": 1000},
}


@pytest.mark.parametrize("channel", sorted(CHANNELS))
def test_an_independent_nelder_mead_fit_agrees(channel):
    truth = CHANNELS[channel]
    x = stats.genextreme.rvs(-truth["xi"], loc=truth["loc"], scale=truth["scale"], size=truth["n"],
                             random_state=np.random.default_rng(len(channel)))
    ours = extremes.fit_gev(x, n_boot=0, return_periods=PERIODS)

    # SciPy's genextreme likelihood on data standardised by the mean and standard deviation (not
    # fowt's median), simplex from the Gumbel moment estimate (not fowt's PWM start or its Newton steps)
    mean, std = x.mean(), x.std()
    z = (x - mean) / std

    def negative_loglik(theta: np.ndarray) -> float:
        value = -np.sum(stats.genextreme.logpdf(z, theta[0], loc=theta[1], scale=np.exp(theta[2])))
        return value if np.isfinite(value) else 1e300

    gumbel_scale = np.sqrt(6.0) / np.pi
    start = np.array([0.0, -np.euler_gamma * gumbel_scale, np.log(gumbel_scale)])
    simplex = optimize.minimize(negative_loglik, start, method="Nelder-Mead",
                                options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 20000, "maxfev": 40000})
    assert simplex.success
    c, loc, scale = simplex.x[0], mean + std * simplex.x[1], std * np.exp(simplex.x[2])

    assert ours["shape_xi"] == pytest.approx(-c, abs=1e-3)
    for period in PERIODS:
        theirs = stats.genextreme.isf(1.0 / period, c, loc=loc, scale=scale)
        assert ours["return_levels"][period] == pytest.approx(theirs, rel=1e-3)
    # ours is the maximum: at least as likely as the simplex's end point
    assert ours["loglik"] >= np.sum(stats.genextreme.logpdf(x, c, loc=loc, scale=scale)) - 1e-6
    assert ours["shape_xi"] == pytest.approx(truth["xi"], abs=0.1)
