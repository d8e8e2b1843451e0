"""Kernel speed: seconds per 2000 s trajectory (1 core, 2 threads), ns per RHS, 10,000-trial projection.

Run on a quiet machine: ``python benchmarks/bench_kernel.py [--trajectories 64] [--repeats 3]``; kernel
timings keep the shortest of the repeats. The projection adds wind and wave synthesis and writing
(float32 Zarr, as the pipeline stores it) to the kernel time.

Where the study's shared folder sits beside the checkout, the same run also times the measured-limit
kernel (``../shared/perf/limit_bench.py``, a yardstick outside fowt) on one core and on 2 threads, and
prints fowt's paper preset beside it. The yardstick prints the wall time of 2 threads; confined to one
CPU (its own process, ``sched_setaffinity``) that is the time of one core. fowt's one-core figures
are measured the same way, in a child process confined to the same CPU, so that on a shared machine
both see the same competition.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import llvmlite.binding as llvm
import numba
import numpy as np

from fowt.inputs.environment import Environment
from fowt.inputs.seeds import seed_table
from fowt.model import integrate as integ
from fowt.model import physics as presets
from fowt.model.rotor import default_rotor_table
from fowt.model.run import RunSettings
from fowt.model.trajectories import to_dataset
from fowt.simulate import output_times_s, trial_seas, trial_winds_mps

N_STUDY = 10_000
YARDSTICK = Path(__file__).resolve().parents[2] / "shared" / "perf" / "limit_bench.py"


def _timed(func, repeats: int = 1) -> float:
    """The shortest of ``repeats`` runs (s): on a shared machine the others only add other work's time."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def _confined(cpu: int | None):
    """A ``preexec_fn`` confining a child process (and every thread it starts) to one CPU, or None."""
    return None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))


def yardstick_s(cpu: int | None) -> float:
    """The yardstick's seconds per trajectory: the wall time of its 2 threads, on CPU ``cpu`` alone if given."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "2",
           "NUMBA_CPU_FEATURES": llvm.get_host_cpu_features().flatten() + ",-prefer-256-bit"}
    result = subprocess.run([sys.executable, str(YARDSTICK)], env=env, cwd=YARDSTICK.parent, capture_output=True,
                            text=True, check=True, preexec_fn=_confined(cpu))
    return float(result.stdout.split()[-1])


def one_core_s(physics_name: str, n: int, repeats: int, cpu: int) -> float:
    """fowt's kernel seconds per trajectory on one thread, in a child process on CPU ``cpu`` alone
    (as the yardstick's one-core figure, so that both share whatever else that CPU runs)."""
    command = [sys.executable, __file__, "--one-core-of", physics_name, "--trajectories", str(n), "--repeats", str(repeats)]
    result = subprocess.run(command, capture_output=True, text=True, check=True, preexec_fn=_confined(cpu))
    return float(result.stdout.split()[-1])


def _inputs(physics: presets.Physics, n: int) -> tuple[np.ndarray, list, float]:
    """Wind and seas of trials 0 … n − 1 of root seed 0, and the seconds their synthesis took."""
    seeds = seed_table(0, range(n))
    start = time.perf_counter()
    wind = trial_winds_mps(seeds["wind_seed"], Environment(), RunSettings())
    seas = trial_seas(seeds["wave_seed"], physics, Environment(), "seedsequence")
    return wind, seas, time.perf_counter() - start


def kernel_s(physics_name: str, n: int, repeats: int, threads: int) -> tuple[float, np.ndarray]:
    """Kernel seconds per trajectory on ``threads`` threads (warm), and the raw output."""
    physics = presets.preset(physics_name)
    table = default_rotor_table()
    wind, seas, _ = _inputs(physics, n)
    integ.integrate(physics, table, RunSettings(duration_s=1.0, spin_up_s=0.0), wind[:1], seas[:1])
    holder: dict[str, np.ndarray] = {}
    seconds = _timed(lambda: holder.update(raw=integ.integrate(physics, table, RunSettings(), wind, seas,
                                                               threads=threads)), repeats)
    return seconds / n, holder["raw"]


def bench(physics_name: str, n: int, repeats: int, one: float) -> None:
    """Prints the preset's figures, given its kernel seconds per trajectory on one core."""
    physics = presets.preset(physics_name)
    run = RunSettings()
    _, _, synth = _inputs(physics, n)
    two, raw = kernel_s(physics_name, n, repeats, threads=2)
    folder = tempfile.mkdtemp()
    try:
        def write() -> None:
            ds = to_dataset(raw, output_times_s(run), physics, np.arange(n)).astype("float32")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ds.to_zarr(os.path.join(folder, "b.zarr"), mode="w", consolidated=True, zarr_format=3)
        writing = _timed(write) / n
    finally:
        shutil.rmtree(folder)
    ns_rhs = one / (4 * run.n_steps) * 1e9
    per_trial_extra = synth / n + writing
    projected_threads = N_STUDY * (two + per_trial_extra)
    projected_jobs = N_STUDY * (one + per_trial_extra) / 2
    print(f"[{physics_name}] {n} trajectories of {run.duration_s:g} s at dt {run.dt_s:g} s "
          f"({physics.wave_components} wave components)")
    print(f"  kernel, 1 core:     {one:.4f} s per trajectory ({ns_rhs:.0f} ns per RHS evaluation)")
    print(f"  kernel, 2 threads:  {two:.4f} s wall per trajectory")
    print(f"  wind + waves:       {synth / n * 1e3:.2f} ms per trajectory; writing: {writing * 1e3:.2f} ms")
    print(f"  10,000 trajectories on 2 cores, end to end: {projected_threads / 60:.1f} min "
          f"(2 threads in one process), {projected_jobs / 60:.1f} min (two single-threaded jobs)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trajectories", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3, help="kernel timings keep the shortest of this many runs")
    parser.add_argument("--one-core-of", metavar="PRESET", help="only print PRESET's one-thread kernel seconds per trajectory")
    args = parser.parse_args()
    warnings.simplefilter("ignore", integ.CoarseTableWarning)
    if args.one_core_of:
        print(kernel_s(args.one_core_of, args.trajectories, args.repeats, threads=1)[0])
        return
    print(f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} threads available, "
          f"load average {os.getloadavg()[0]:.2f}")
    cpu = min(os.sched_getaffinity(0))
    names = ("paper", "corrected")
    one = {name: one_core_s(name, args.trajectories, args.repeats, cpu) for name in names}
    limit = None
    if YARDSTICK.exists():
        limit = yardstick_s(cpu), yardstick_s(None)
        print(f"[yardstick] {YARDSTICK}: {limit[0]:.4f} s per trajectory on 1 core, {limit[1]:.4f} s wall on 2 threads")
    for name in names:
        bench(name, args.trajectories, args.repeats, one[name])
    print(f"corrected / paper on 1 core: {one['corrected'] / one['paper']:.2f}")
    if limit is not None:
        print(f"paper / yardstick on 1 core: {one['paper'] / limit[0]:.2f}; "
              f"on 2 threads: {kernel_s('paper', args.trajectories, args.repeats, threads=2)[0] / limit[1]:.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
