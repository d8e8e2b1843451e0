"""The tails validation of docs/tails.md: subset simulation against brute force on the real model.

Reads the brute-force per-trial extremes (``bench_tails_bruteforce.py``'s file, or its scratch
folder of finished batches; both outside the checkout) and the ``tails.zarr`` of ``fowt tails`` runs
of the same physics, and writes ``benchmarks/kept/tails_validation.json`` and each score's rarest
tenth of the brute-force values, ``benchmarks/kept/tails_bruteforce_tail.npz`` (what
``tests/analysis/test_tails_validation.py`` checks), the Markdown tables between the ``tails-validation`` markers of docs/tails.md, and the
figure docs/figures/tails_validation.png:

    python benchmarks/tails_validation.py --bruteforce /tmp/fowt-bf/tails_bruteforce.npz \\
        --sus /tmp/fowt-sus/max_surge/tails.zarr --sus /tmp/fowt-sus/absmax_pitch/tails.zarr

For each score: at the levels brute force exceeds with P = 1e-2 … 1e-4, the brute-force estimate
with its Clopper–Pearson 95 % interval against the subset-simulation CCDF (runs combined, read
off its stored curve): whether it lies inside the brute-force interval, and how many combined
standard deviations (log scale) the two are apart; the spread of the runs against the CoV they state; at the last level
(1e-6 for max surge) the level with its interval against the GEV extrapolation of the brute-force
maxima; the costs; and the wind-or-waves question in the tail.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from fowt import store
from fowt.analysis.extremes import fit_gev
from fowt.analysis.scores import Score, from_extremes
from fowt.analysis.tail_dataset import score_view, scores_of
from fowt.analysis.tails import Z_95, brute_force_ccdf
from fowt.pipeline.stages.comparison import replace_generated

REPO = Path(__file__).resolve().parents[1]
COMPARED = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4)
#: The allowed ratio of the runs' spread to their stated CoV (the issue's factor).
COV_FACTOR = 1.5


def load_bruteforce(path: Path) -> dict[str, np.ndarray]:
    """Columns of per-trial extremes from the benchmark's file, or from its scratch folder (finished
    batches in order, stopping at the first gap)."""
    if path.is_dir():
        parts = sorted(path.glob("*-*-*.npy"))
        values, expected = [], 0
        for part in parts:
            first, last = (int(x) for x in part.stem.split("-")[1:3])
            if first != expected:
                break
            values.append(np.load(part))
            expected = last
        from bench_tails_bruteforce import VARIABLES  # the script beside this one

        from fowt.analysis.scores import brute_force_columns

        columns = list(brute_force_columns(VARIABLES))
        table = np.concatenate(values)
    else:
        data = np.load(path)
        columns, table = [str(c) for c in data["columns"]], data["values"]
    return {name: table[:, i].astype(np.float64) for i, name in enumerate(columns)}


def _interpolate(levels: np.ndarray, probabilities: np.ndarray, at: float, score: Score) -> float:
    """log P of the stored curve at ``at``, linear in the level (the curve runs with g)."""
    g, target = score.sign * levels, score.sign * at
    keep = np.isfinite(g) & (probabilities > 0)
    if not keep.any() or target < g[keep].min() or target > g[keep].max():
        return math.nan
    return float(np.exp(np.interp(target, g[keep], np.log(probabilities[keep]))))


def _log_z(a: float, a_low: float, a_high: float, b: float, b_low: float, b_high: float) -> float:
    """(log a − log b) over the two estimates' combined standard deviation on the log scale, each
    read off its 95 % interval: how many σ apart they are."""
    sigma = [(math.log(high) - math.log(low)) / (2 * Z_95) for low, high in ((a_low, a_high), (b_low, b_high))]
    return (math.log(a) - math.log(b)) / math.hypot(*sigma)


def compare_score(one, brute: np.ndarray, score: Score, trial_seconds: float, costs: dict) -> dict:
    """The comparison of one score (module docstring)."""
    g = score.exceedance(brute)
    rows = []
    curve_levels = one["curve_level"].values
    runs = one["curve_run_probability"].values
    for p in COMPARED:
        level = float(score.level(np.quantile(g, 1.0 - p)))
        empirical = brute_force_ccdf(brute, score, np.array([level])).iloc[0]
        sus = _interpolate(curve_levels, one["curve_probability"].values, level, score)
        per_run = np.array([_interpolate(curve_levels, r, level, score) for r in runs])
        stated = _interpolate(curve_levels, one["curve_cov"].values, level, score) * math.sqrt(len(runs))
        spread = float(np.std(per_run, ddof=1) / np.mean(per_run)) if np.all(np.isfinite(per_run)) else math.nan
        lower = _interpolate(curve_levels, one["curve_lower"].values, level, score)
        upper = _interpolate(curve_levels, one["curve_upper"].values, level, score)
        z = _log_z(sus, lower, upper, float(empirical["probability"]), float(empirical["lower"]), float(empirical["upper"]))
        rows.append({"nominal": p, "level": level, "brute_force": float(empirical["probability"]), "z": z,
                     "consistent": bool(abs(z) < Z_95),
                     "brute_lower": float(empirical["lower"]), "brute_upper": float(empirical["upper"]),
                     "count": int(empirical["count"]), "sus": sus, "sus_lower": lower, "sus_upper": upper,
                     "inside": bool(empirical["lower"] <= sus <= empirical["upper"]),
                     "cov_stated_per_run": stated, "cov_spread_per_run": spread,
                     "cov_ratio": spread / stated if stated > 0 else math.nan})
    finite = np.flatnonzero(np.isfinite(one["level"].values))[-1]
    last = {k: float(one[k].values[finite]) for k in ("level", "level_lower", "level_upper", "probability", "lower",
                                                     "upper", "cov", "cov_spread", "nominal")}
    periods = [1.0 / last["probability"], 1e6]
    gev = fit_gev(brute, 200, return_periods=periods, kind="min" if score.sense == "min" else "max")
    gev_level, (gev_low, gev_high) = gev["return_levels"][periods[0]], gev["return_level_ci"][periods[0]]
    diverged = {key: float(one[f"diverged_{key}"].values) if f"diverged_{key}" in one else math.nan
                for key in ("probability", "lower", "upper")}
    evaluations = int(one.attrs["evaluations"])
    brute_equivalent = (1.0 - last["probability"]) / (last["probability"] * max(last["cov"], last["cov_spread"]) ** 2)
    attribution = []
    if "tail_probability" in one:
        for i in range(one.sizes["tail"]):
            attribution.append({key: (str(one[f"tail_{key}"].values[i]) if key == "verdict" else float(one[f"tail_{key}"].values[i]))
                                for key in ("probability", "level", "p_given_wind", "p_given_wind_lower",
                                            "p_given_wind_upper", "p_given_waves", "p_given_waves_lower",
                                            "p_given_waves_upper", "verdict")})
    return {
        "score": score.name, "units": score.units, "runs": int(one.sizes["run"]), "n_bruteforce": int(brute.size),
        "comparison": rows, "last": last,
        "gev": {"level": gev_level, "lower": gev_low, "upper": gev_high, "shape_xi": gev["shape_xi"], "note": gev["note"],
                "level_1e-6": gev["return_levels"][1e6], "lower_1e-6": gev["return_level_ci"][1e6][0],
                "upper_1e-6": gev["return_level_ci"][1e6][1]},
        "diverged": diverged, "last_level_diverged": bool(not np.isfinite(one["level"].values[-1])),
        "gev_brackets": bool(min(gev_high, last["level_upper"]) >= max(gev_low, last["level_lower"])),
        "cost": {"evaluations": evaluations, "wall_s": costs["wall_s"], "cpu_s": costs["cpu_s"],
                 "bruteforce_trials_for_same_cov": brute_equivalent,
                 "bruteforce_cpu_s_for_same_cov": brute_equivalent * trial_seconds},
        "attribution": attribution,
    }


def markdown(results: list[dict]) -> str:
    lines = []
    for r in results:
        lines += [f"**{r['score']}** ({r['units']}; {r['runs']} runs against {r['n_bruteforce']:,} brute-force trials)", "",
                  "| P (brute force) | level | brute force [95 %] | subset simulation [95 %] | inside | apart (σ) | CoV stated / spread (per run) |",
                  "|---|---|---|---|---|---|---|"]
        for c in r["comparison"]:
            lines.append(f"| {c['nominal']:.0e} | {c['level']:.4g} | {c['brute_force']:.2e} [{c['brute_lower']:.2e}, "
                         f"{c['brute_upper']:.2e}] | {c['sus']:.2e} [{c['sus_lower']:.2e}, {c['sus_upper']:.2e}] | "
                         f"{'yes' if c['inside'] else 'no'} | {c['z']:+.1f} | {c['cov_stated_per_run']:.2f} / "
                         f"{c['cov_spread_per_run']:.2f} |")
        last, gev, cost, diverged = r["last"], r["gev"], r["cost"], r["diverged"]
        lines += ["", f"Deepest finite level: P = {last['probability']:.2g} [{last['lower']:.2g}, {last['upper']:.2g}] "
                  f"(CoV {last['cov']:.2f}, spread {last['cov_spread']:.2f}) at **{last['level']:.4g} {r['units']}** "
                  f"[{last['level_lower']:.4g}, {last['level_upper']:.4g}]; the GEV fit of the brute-force extremes "
                  f"(ξ = {gev['shape_xi']:.3f}) puts that probability at {gev['level']:.4g} [{gev['lower']:.4g}, "
                  f"{gev['upper']:.4g}] {r['units']}: the intervals {'overlap' if r['gev_brackets'] else 'do not overlap'}. "
                  f"Its once-in-a-million level: {gev['level_1e-6']:.4g} [{gev['lower_1e-6']:.4g}, {gev['upper_1e-6']:.4g}] "
                  f"{r['units']}."]
        if r["last_level_diverged"]:
            lines += ["", f"**Below that, the tail is the model's divergence:** in the runs' last level every sample "
                      f"beyond the threshold left the model's envelope; trials diverge with P = "
                      f"{diverged['probability']:.2g} [{diverged['lower']:.2g}, {diverged['upper']:.2g}] per trial."]
        lines += ["", f"Cost: {cost['evaluations']:,} trials, {cost['wall_s'] / 60:.1f} min wall and {cost['cpu_s'] / 60:.1f} "
                  f"min CPU for all runs; brute force needs {cost['bruteforce_trials_for_same_cov']:.3g} trials "
                  f"({cost['bruteforce_cpu_s_for_same_cov'] / 86400:.3g} CPU-days at its measured rate) for the same CoV "
                  "at the deepest finite level.", ""]
        if r["attribution"]:
            lines += ["| tail level P | level | P(exceed \\| this wind) | P(exceed \\| these waves) | verdict |", "|---|---|---|---|---|"]
            for a in r["attribution"]:
                lines.append(f"| {a['probability']:.1e} | {a['level']:.4g} | {a['p_given_wind']:.2f} [{a['p_given_wind_lower']:.2f}, "
                             f"{a['p_given_wind_upper']:.2f}] | {a['p_given_waves']:.2f} [{a['p_given_waves_lower']:.2f}, "
                             f"{a['p_given_waves_upper']:.2f}] | {a['verdict']} |")
            lines.append("")
    return "\n".join(lines)


def figure(results: list[dict], sus: dict, brute: dict, path: Path) -> None:
    from fowt.figures import style as plotting

    with plotting.style():
        fig, axes = plotting.new_figure(len(results), ncols=len(results), panel_size=(4.6, 3.4))
        for ax, r in zip(axes, results):
            score = Score.parse(r["score"])
            one, values = sus[r["score"]], brute[r["score"]]
            levels = one["curve_level"].values
            ax.fill_between(levels, one["curve_lower"].values, one["curve_upper"].values, color="#d62728", alpha=0.2, linewidth=0)
            ax.plot(levels, one["curve_probability"].values, color="#d62728", label=f"subset simulation, {r['runs']} runs")
            grid = np.linspace(np.nanmin(levels), np.max(values) if score.sign > 0 else np.min(values), 150)
            empirical = brute_force_ccdf(values, score, grid)
            seen = empirical["count"].to_numpy() > 0
            ax.fill_between(grid[seen], empirical["lower"][seen], empirical["upper"][seen], color="#1f77b4", alpha=0.2, linewidth=0)
            ax.step(grid[seen], empirical["probability"][seen], where="post", color="#1f77b4",
                    label=f"brute force, {values.size:,} trials")
            last, gev = r["last"], r["gev"]
            ax.errorbar([last["level"]], [last["probability"]], xerr=[[last["level"] - last["level_lower"]],
                        [last["level_upper"] - last["level"]]], color="#d62728", marker="o", capsize=3)
            ax.errorbar([gev["level"], gev["level_1e-6"]], [last["probability"], 1e-6],
                        xerr=[[abs(gev["level"] - gev["lower"]), abs(gev["level_1e-6"] - gev["lower_1e-6"])],
                              [abs(gev["upper"] - gev["level"]), abs(gev["upper_1e-6"] - gev["level_1e-6"])]],
                        color="#2ca02c", marker="s", capsize=3, linestyle="none", label="GEV of the brute-force extremes")
            diverged = r["diverged"]
            if r["last_level_diverged"] and diverged["probability"] > 0:
                ax.axhspan(diverged["lower"], diverged["upper"], color="0.5", alpha=0.25, linewidth=0,
                           label=f"P(the trial diverges) = {diverged['probability']:.1g}")
            ax.set_yscale("log")
            ax.set_xlabel(f"{score.name.replace('_', ' ')} [{score.units}]")
            ax.set_ylabel("P(beyond the level) per 1500 s trial")
            ax.legend(frameon=False, loc="lower left")
        plotting.save_figure(fig, path)


#: The share of brute-force trials kept for the test: every compared level (P <= 1e-2) lies in it.
KEPT_SHARE = 0.1


def kept_tail(values: np.ndarray, score: Score) -> np.ndarray:
    """The rarest :data:`KEPT_SHARE` of a score's brute-force values (float32), enough to count every
    compared level's exceedances; the rest lie below them all."""
    g = score.exceedance(values)
    keep = g >= np.quantile(g, 1.0 - KEPT_SHARE)
    return values[keep].astype(np.float32)


def run_costs(store_path: Path, score: str) -> dict:
    """Wall and CPU seconds of a score's runs: ``fowt tails``' tails_costs.json beside the store."""
    return json.loads((store_path.parent / "tails_costs.json").read_text(encoding="utf-8"))[score]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bruteforce", type=Path, required=True)
    parser.add_argument("--sus", type=Path, action="append", required=True, help="a tails.zarr (repeatable)")
    parser.add_argument("--results", type=Path, default=REPO / "benchmarks" / "kept" / "tails_validation.json")
    parser.add_argument("--kept", type=Path, default=REPO / "benchmarks" / "kept" / "tails_bruteforce_tail.npz",
                        help="the brute-force tail the test reads (each score's rarest tenth and the trial count)")
    parser.add_argument("--document", type=Path, default=REPO / "docs" / "tails.md")
    parser.add_argument("--figure", type=Path, default=REPO / "docs" / "figures" / "tails_validation.png")
    args = parser.parse_args()
    columns = load_bruteforce(args.bruteforce)
    n = len(next(iter(columns.values())))
    data = np.load(args.bruteforce) if args.bruteforce.is_file() else None
    trial_seconds = float(data["cpu_s"]) / max(int(data["trials_simulated"]), 1) if data is not None else 0.045
    results, sus, brute = [], {}, {}
    for path in args.sus:
        tails = store.open_store(path)
        for name in scores_of(tails):
            score = Score.parse(name)
            one = score_view(tails, name).load()
            values = from_extremes(score, columns[f"max_{score.variable}"], columns[f"min_{score.variable}"])
            values = values[np.isfinite(values)]
            sus[name], brute[name] = one, values
            results.append(compare_score(one, values, score, trial_seconds, run_costs(path, name)))
    args.results.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.kept, **{name: kept_tail(values, Score.parse(name)) for name, values in brute.items()},
                        n_trials=n)
    args.results.write_text(json.dumps({"n_bruteforce": n, "scores": results}, indent=2) + "\n", encoding="utf-8")
    document = args.document.read_text(encoding="utf-8")
    args.document.write_text(replace_generated(document, "tails-validation", markdown(results)), encoding="utf-8")
    figure(results, sus, brute, args.figure)
    print(markdown(results))


if __name__ == "__main__":
    main()
