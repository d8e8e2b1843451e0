"""A block job's cost beyond its kernel time (issue 12's per-block overhead), on one core.

    .venv/bin/python benchmarks/bench_block.py                 # the default block: 2,500 trials
    .venv/bin/python benchmarks/bench_block.py --trials 250 --chunk-size 250

It times, one after the other on the same CPU, (1) the kernel alone integrating the block's
trials in the job's batches (their wind and waves synthesized beforehand, not timed) and (2) the whole block job,
``fowt simulate-block`` in its own process exactly as the pipeline runs it (start-up, imports,
rotor table, numba cache load, wind and wave synthesis, the kernel, writing the store). Both are
CPU times (the child's ``rusage``; the kernel's ``process_time``), which other work on the
machine disturbs least. The overhead is (2) − (1), printed in seconds and as a share of (1);
the target is ≤ 10 % at the default block size.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _study():
    """The default study (config/config.yaml), validated."""
    import yaml

    from fowt.pipeline.config import default_config_path, validate_config

    return validate_config(yaml.safe_load(default_config_path().read_text()), base_dir=REPO)


def _spec(folder: Path, chunk_size: int | None) -> tuple[Path, Path, str]:
    """simulation.json and the rotor table of the default study, written as the pipeline does."""
    from fowt.pipeline.config import canonical_json, config_hash

    study = _study()
    simulation = study.simulation_spec()
    simulation_hash = config_hash(simulation)
    spec = folder / "simulation.json"
    spec.write_text(canonical_json({"simulation": simulation, "chunk_size": chunk_size, "time_chunk": study.time_chunk,
                                    "diverged_trials": "stop"}))
    return spec, study.rotor.file(), simulation_hash


def kernel_cpu_s(n: int, batch: int) -> float:
    """CPU seconds of the kernel alone for trials 0 … n − 1 of the default study (one thread), in
    batches of ``batch`` trials as the block job integrates them."""
    from fowt.inputs.environment import Environment
    from fowt.inputs.seeds import seed_table
    from fowt.model import integrate as integ
    from fowt.model import physics as presets
    from fowt.model.rotor import default_rotor_table
    from fowt.model.run import RunSettings
    from fowt.simulate import trial_seas, trial_winds_mps

    warnings.simplefilter("ignore", integ.CoarseTableWarning)
    physics, table, run = presets.preset("paper"), default_rotor_table(), RunSettings()
    total = 0.0
    for first in range(0, n, batch):
        seeds = seed_table(2024, range(first, min(n, first + batch)))
        wind = trial_winds_mps(seeds["wind_seed"], Environment(), run)
        seas = trial_seas(seeds["wave_seed"], physics, Environment(), "seedsequence")
        if first == 0:  # the compiled kernel loaded before timing
            integ.integrate(physics, table, RunSettings(duration_s=1.0, spin_up_s=0.0), wind[:1], seas[:1], threads=1)
        start = time.process_time()
        integ.integrate(physics, table, run, wind, seas, threads=1)
        total += time.process_time() - start
    return total


def block_cpu_s(n: int, chunk_size: int | None) -> tuple[float, float]:
    """CPU and wall seconds of ``fowt simulate-block`` for trials 0 … n − 1 in its own process."""
    folder = Path(tempfile.mkdtemp())
    try:
        spec, rotor, simulation_hash = _spec(folder, chunk_size)
        output = folder / "blocks" / simulation_hash / f"trials-{0:07d}-{n:07d}.zarr"
        output.parent.mkdir(parents=True)
        command = [str(Path(sys.executable).parent / "fowt"), "simulate-block", "--spec", str(spec), "--rotor-table",
                   str(rotor), "--start", "0", "--stop", str(n), "--threads", "1", "--no-progress", "--output", str(output)]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, wall
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    from fowt.pipeline.stages.simulation import integration_batch

    study = _study()
    parser.add_argument("--trials", type=int, default=study.block_size,
                        help=f"trials in the block (default: the study's block_size, {study.block_size})")
    parser.add_argument("--chunk-size", type=int, default=study.trials_per_chunk,
                        help=f"trials per chunk (default: the study's, {study.trials_per_chunk})")
    args = parser.parse_args()
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # both on one CPU, the child too
    print(f"load average {os.getloadavg()[0]:.2f}; a block of {args.trials} trials in chunks of {args.chunk_size} "
          f"trials x {_study().time_chunk} samples")
    block, wall = block_cpu_s(args.trials, args.chunk_size)
    kernel = kernel_cpu_s(args.trials, min(integration_batch(args.chunk_size), args.trials))
    overhead = block - kernel
    print(json.dumps({"trials": args.trials, "chunk_size": args.chunk_size, "kernel_cpu_s": round(kernel, 2),
                      "block_cpu_s": round(block, 2), "block_wall_s": round(wall, 2)}))
    print(f"  kernel alone   {kernel:7.1f} CPU-s ({kernel / args.trials:.4f} s per trial)")
    print(f"  block job      {block:7.1f} CPU-s ({wall:.1f} s wall)")
    print(f"  beyond kernel  {overhead:7.1f} s = {100 * overhead / kernel:.1f} % of the kernel time (target <= 10 %)")


if __name__ == "__main__":
    main()
