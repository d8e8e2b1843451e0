"""Brute force for the tails validation: the per-trial maxima and minima of many trials of a study.

Simulates trials 0 … N−1 of a config (default config/tails.yaml: the study's physics, 100,000
trials) exactly as the pipeline's blocks do (``fowt.simulate.simulate_trials``: trial i depends on
(seed_root, i) alone), keeps only each trial's max and min of the tail channels, and writes them
to one small file (float32, 4.8 MB at 100,000 trials) that the tails test and
docs/tails.md read, so that the table is regenerated without simulating again.

Hours of CPU: run it in the background in a scratch folder outside the checkout. Finished batches
are kept in ``--scratch`` and a restarted run skips them; the output is written once, atomically,
when every batch is done.

    python benchmarks/bench_tails_bruteforce.py --scratch /tmp/fowt-bruteforce \
        --output /tmp/fowt-bf/tails_bruteforce.npz
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import yaml

from fowt.analysis.scores import Score, brute_force_columns
from fowt.model.rotor import rotor_table
from fowt.pipeline.config import merge_config, validate_config
from fowt.simulate import simulate_trials

REPO = Path(__file__).resolve().parents[1]
#: The channels whose per-trial extremes are kept.
VARIABLES: tuple[str, ...] = ("surge", "heave", "pitch", "pitch_rate", "tendon_tension", "rotor_speed")


def _study(config_path: Path, n_trials: int | None):
    base = yaml.safe_load((REPO / "config" / "config.yaml").read_text(encoding="utf-8"))
    merged = merge_config(base, yaml.safe_load(config_path.read_text(encoding="utf-8")) or {})
    if n_trials is not None:
        merged["n_trials"] = n_trials
    return validate_config(merged, base_dir=REPO)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=REPO / "config" / "tails.yaml")
    parser.add_argument("--trials", type=int, default=None, help="trials (default: the config's n_trials)")
    parser.add_argument("--batch", type=int, default=1024, help="trials per batch (and per scratch file)")
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--scratch", type=Path, required=True, help="folder for finished batches (outside the checkout)")
    parser.add_argument("--output", type=Path, required=True, help="the extremes file (outside the checkout)")
    args = parser.parse_args()

    study = _study(args.config, args.trials)
    table = rotor_table(study.rotor.name or study.rotor.path)
    columns = brute_force_columns(VARIABLES)
    scores = [Score.parse(c) for c in columns]
    args.scratch.mkdir(parents=True, exist_ok=True)
    started, cpu_started, simulated = time.perf_counter(), time.process_time(), 0
    print(f"brute force: {study.n_trials} trials of simulation {study.simulation_hash} in batches of {args.batch}, "
          f"{args.threads} threads; load average {os.getloadavg()[0]:.2f}", flush=True)
    parts = []
    for first in range(0, study.n_trials, args.batch):
        last = min(first + args.batch, study.n_trials)
        part = args.scratch / f"{study.simulation_hash}-{first:07d}-{last:07d}.npy"
        if not part.exists():
            ds = simulate_trials(range(first, last), study.seed_root, physics=study.physics,
                                 environment=study.environment, run=study.run, rotor_table=table,
                                 wave_phases=study.wave_phases, threads=args.threads, progress=False,
                                 diverged="exclude")
            values = np.stack([score.values(ds) for score in scores], axis=1)
            tmp = part.with_suffix(".tmp.npy")
            np.save(tmp, values)
            os.replace(tmp, part)
            simulated += last - first
            elapsed = time.perf_counter() - started
            print(f"  trials {first}..{last - 1}: {simulated / elapsed:.1f} trials/s, "
                  f"{elapsed / 60:.1f} min so far", flush=True)
        parts.append(np.load(part))
    values = np.concatenate(parts)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    args.output.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.output.with_name(args.output.stem + ".tmp.npz")
    np.savez(tmp, values=values.astype(np.float32), columns=np.array(columns), n_trials=study.n_trials,
             simulation_hash=study.simulation_hash, seed_root=study.seed_root,
             wall_s=wall, cpu_s=cpu, trials_simulated=simulated)
    os.replace(tmp, args.output)
    diverged = int(np.isnan(values[:, 0]).sum())
    print(f"brute force: {study.n_trials} trials ({simulated} simulated now) in {wall / 60:.1f} min wall, "
          f"{cpu / 60:.1f} min CPU; {diverged} diverged -> {args.output}")


if __name__ == "__main__":
    main()
