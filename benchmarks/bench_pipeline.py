"""Benchmark a whole pipeline run: wall time, peak memory, store size (targets of the full study).

    .venv/bin/python benchmarks/bench_pipeline.py                  # the full default study, snakemake -c2
    .venv/bin/python benchmarks/bench_pipeline.py --configfile config/quick.yaml
    .venv/bin/python benchmarks/bench_pipeline.py --config n_trials=200   # a slice, extrapolated
    .venv/bin/python benchmarks/bench_pipeline.py --trials 1000 10000     # cost against trials

It runs ``snakemake --cores N`` on the repository's Snakefile in a scratch working directory
(``benchmarks/output/<label>/`` by default; a fresh ``results/`` unless ``--reuse``), shows
Snakemake's progress as it goes, and samples the resident memory of the whole process tree
(Snakemake and every job) twice a second. It writes ``benchmarks/output/<label>.json`` with:

- ``wall_s``: wall time of the run;
- ``peak_rss_bytes``: the largest summed RSS of the process tree seen (all concurrent jobs);
- ``store_bytes``: disk use of ``results/`` (hard-linked files counted once: the ensemble shares
  its chunks with the blocks), plus a per-product breakdown;
- per-rule totals from the rules' ``benchmark:`` files (count, seconds, max RSS);
- for a run with fewer trials than the full study, ``extrapolated_full_wall_s``: the time of the
  stages that grow with the trial count (simulation, ensemble, the one pass of the reductions) scaled to
  10,000 trials, plus the rest as measured (a rough guide only; so is the extrapolated store size).

With ``--trials N1 N2 …`` it runs the study at each count and fits wall = intercept + slope ×
trials (printing both and the projection to 100,000 trials, ``benchmarks/output/scaling.json``).
Where ``../shared`` sits beside the checkout, it then times the yardstick
(``../shared/perf/limit_bench.py``) and fowt's paper kernel on one core, and prints beside the
runs the yardstick's kernel time for the study and each run's per-block overhead: the blocks' CPU
time beyond fowt's kernel time for the same trials.

Targets for the full default run (10,000 trials, ``snakemake -c2``): ≤ 8 min wall,
≤ 2 GB peak memory, store ≤ 2 GB. Linux only (reads /proc).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUTPUT = REPO / "benchmarks" / "output"
#: issue 12: the whole study in 8 minutes on two cores and 2 GB; the store at most 2 GB
TARGETS = {"wall_s": 8 * 60, "peak_rss_bytes": 2 * 10**9, "store_bytes": 2 * 10**9}
FULL_TRIALS = 10_000
SCALES_WITH_TRIALS = ("simulate_block", "ensemble", "reductions", "seeds")
PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096
LOAD_BEFORE = os.getloadavg()[0]


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
            tree.setdefault(int(fields[1]), []).append(int(entry))
        except (OSError, IndexError, ValueError):
            continue
    return tree


def tree_rss(root: int) -> int:
    """Summed resident memory (bytes) of ``root`` and all its descendants."""
    tree = _children()
    total, stack = 0, [root]
    while stack:
        pid = stack.pop()
        stack.extend(tree.get(pid, []))
        try:
            with open(f"/proc/{pid}/statm", encoding="ascii") as handle:
                total += int(handle.read().split()[1]) * PAGE
        except (OSError, IndexError, ValueError):
            continue
    return total


class MemorySampler(threading.Thread):
    def __init__(self, pid: int, interval: float = 0.5) -> None:
        super().__init__(daemon=True)
        self.pid, self.interval, self.peak = pid, interval, 0
        self._halt = threading.Event()

    def run(self) -> None:
        while not self._halt.is_set():
            self.peak = max(self.peak, tree_rss(self.pid))
            self._halt.wait(self.interval)

    def stop(self) -> int:
        self._halt.set()
        self.join()
        return self.peak


def disk_usage(path: Path) -> tuple[int, int]:
    """(allocated bytes, apparent bytes) of the files under ``path``, each inode counted once."""
    seen: set[tuple[int, int]] = set()
    allocated = apparent = 0
    for root, _, files in os.walk(path):
        for name in files:
            try:
                st = os.lstat(os.path.join(root, name))
            except OSError:
                continue
            key = (st.st_dev, st.st_ino)
            if key in seen:
                continue
            seen.add(key)
            allocated += st.st_blocks * 512
            apparent += st.st_size
    return allocated, apparent


def _benchmark_files(logs: Path) -> list[tuple[str, Path]]:
    """``(rule, tsv)`` of every ``benchmark:`` file: ``logs/benchmarks/`` and, for a multi-study
    run, each study's ``logs/studies/<name>/benchmarks/`` (its rules named ``<name>_<rule>``)."""
    roots = [("", logs / "benchmarks")]
    roots += [(f"{study.name}_", study / "benchmarks") for study in sorted((logs / "studies").glob("*")) if study.is_dir()]
    return [(prefix + tsv.relative_to(root).parts[0].removesuffix(".tsv"), tsv)
            for prefix, root in roots for tsv in sorted(root.rglob("*.tsv"))]


def rule_benchmarks(logs: Path) -> dict[str, dict[str, float]]:
    """Per rule: jobs, total and max wall seconds, CPU seconds, max RSS (MB) from the ``benchmark:`` TSVs."""
    out: dict[str, dict[str, float]] = {}
    for rule, tsv in _benchmark_files(logs):
        with open(tsv, newline="") as handle:
            rows = list(csv.DictReader(handle, delimiter="\t"))
        for row in rows:
            entry = out.setdefault(rule, {"jobs": 0, "total_s": 0.0, "max_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0})
            seconds = float(row.get("s", 0) or 0)
            cpu = row.get("cpu_time", "NA")
            if cpu not in ("NA", "", None):
                entry["cpu_s"] += float(cpu)
            rss = row.get("max_rss", "NA")
            entry["jobs"] += 1
            entry["total_s"] += seconds
            entry["max_s"] = max(entry["max_s"], seconds)
            if rss not in ("NA", "", None):
                entry["max_rss_mb"] = max(entry["max_rss_mb"], float(rss))
    return out


def _fmt_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1000
    return f"{n:.1f} TB"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configfile", nargs="+", default=[], help="config variants merged on config/config.yaml")
    parser.add_argument("--config", nargs="+", default=[], metavar="KEY=VALUE", help="Snakemake --config overrides")
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--label", help="name of the run (default: from the config)")
    parser.add_argument("--workdir", type=Path, help="working directory (default: benchmarks/output/<label>)")
    parser.add_argument("--reuse", action="store_true", help="keep an existing results/ (measure an incremental run)")
    parser.add_argument("--clean", action="store_true", help="delete the working directory afterwards")
    parser.add_argument("--trials", nargs="+", type=int, metavar="N",
                        help="run the study at each of these trial counts (n_trials=N) and fit the cost: "
                             "slope (s per trial), intercept (fixed s), projection to 100,000")
    parser.add_argument("--no-yardstick", action="store_true",
                        help="skip the yardstick and kernel timings (../shared/perf/limit_bench.py)")
    parser.add_argument("snakemake_args", nargs=argparse.REMAINDER, help="after --: more snakemake arguments")
    return parser


def run_pipeline(args: argparse.Namespace, config: list[str], label: str | None = None) -> dict:
    """One ``snakemake`` run with the ``--config`` overrides ``config``: its record (also written as JSON)."""
    label = label or args.label or "-".join(
        [Path(c).stem for c in args.configfile] + [c.replace("=", "") for c in config]
    ) or "default"
    workdir = (args.workdir or OUTPUT / label).resolve()
    if not args.reuse:
        for name in ("results", "logs", ".snakemake"):
            shutil.rmtree(workdir / name, ignore_errors=True)
    workdir.mkdir(parents=True, exist_ok=True)

    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir),
           "--cores", str(args.cores)]
    if args.configfile:
        cmd += ["--configfile", *[str(Path(c).resolve()) for c in args.configfile]]
    if config:
        cmd += ["--config", *config]
    extra = [a for a in args.snakemake_args if a != "--"]
    cmd += extra
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    print("$", " ".join(cmd), flush=True)

    started = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env)
    sampler = MemorySampler(proc.pid)
    sampler.start()
    code = proc.wait()
    wall = time.perf_counter() - started
    peak = sampler.stop()

    results = workdir / "results"
    allocated, apparent = disk_usage(results) if results.exists() else (0, 0)
    products = {}
    if results.exists():
        for entry in sorted(results.iterdir()):
            products[entry.name] = disk_usage(entry)[0] if entry.is_dir() else entry.stat().st_blocks * 512
    rules = rule_benchmarks(workdir / "logs")
    n_trials = block_size = None
    ensemble_meta = results / "ensemble.zarr" / "zarr.json"
    if ensemble_meta.exists():
        ensemble_attrs = json.loads(ensemble_meta.read_text()).get("attributes", {})
        n_trials, block_size = ensemble_attrs.get("n_trials"), ensemble_attrs.get("block_size")
    record = {
        "label": label,
        "command": cmd,
        "exit_code": code,
        "cores": args.cores,
        "n_trials": n_trials,
        "block_size": block_size,
        "wall_s": round(wall, 1),
        "peak_rss_bytes": peak,
        "store_bytes": allocated,
        "store_apparent_bytes": apparent,
        "products_bytes": products,
        "rules": rules,
        "host": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average_before": LOAD_BEFORE,
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "targets": TARGETS,
    }
    growing = [rule for rule in rules if any(rule == r or rule.endswith(f"_{r}") for r in SCALES_WITH_TRIALS)]
    if n_trials and n_trials < FULL_TRIALS and any(rule.endswith("simulate_block") for rule in rules):
        # the stages whose work grows with the trial count (in every study), spread over the cores
        scaled = sum(rules[rule]["total_s"] for rule in growing) / max(1, args.cores)
        factor = FULL_TRIALS / n_trials
        record["extrapolated_full_wall_s"] = round(wall + scaled * (factor - 1), 1)
        record["extrapolated_full_store_bytes"] = int(
            products.get("blocks", 0) * factor + (allocated - products.get("blocks", 0))
        )
    OUTPUT.mkdir(parents=True, exist_ok=True)
    out = OUTPUT / f"{label}.json"
    out.write_text(json.dumps(record, indent=2) + "\n")

    print(f"\n{label}: exit {code}, {n_trials} trials, {args.cores} cores")
    print(f"  wall time     {wall / 60:8.2f} min   (target <= {TARGETS['wall_s'] / 60:.0f} min for the full study)")
    print(f"  peak memory   {_fmt_bytes(peak):>10}   (target <= {_fmt_bytes(TARGETS['peak_rss_bytes'])})")
    print(f"  results/      {_fmt_bytes(allocated):>10}   (target <= {_fmt_bytes(TARGETS['store_bytes'])}; apparent {_fmt_bytes(apparent)})")
    for name, size in products.items():
        print(f"    {name:<20} {_fmt_bytes(size):>10}")
    print(f"  {'stage (rule)':<22} {'jobs':>5} {'wall s':>9} {'CPU s':>9} {'max RSS':>9}   (summed over its jobs)")
    for rule, entry in sorted(rules.items(), key=lambda item: -item[1]["total_s"]):
        print(f"  {rule:<22} {int(entry['jobs']):5d} {entry['total_s']:9.1f} {entry['cpu_s']:9.1f} "
              f"{entry['max_rss_mb']:6.0f} MB")
    if "extrapolated_full_wall_s" in record:
        print(f"  extrapolated to {FULL_TRIALS} trials: wall {record['extrapolated_full_wall_s'] / 60:.1f} min, "
              f"store {_fmt_bytes(record['extrapolated_full_store_bytes'])}")
    print(f"  -> {out}")
    if args.clean:
        shutil.rmtree(workdir, ignore_errors=True)
    return record


def kernel_figures() -> dict[str, float] | None:
    """The yardstick's and fowt's paper kernel, s per trajectory, on one core and (yardstick) 2 threads,
    measured now by ``bench_kernel.py``'s functions; None without ``../shared``."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_kernel

    if not bench_kernel.YARDSTICK.exists():
        return None
    cpu = min(os.sched_getaffinity(0))
    return {"yardstick_one_core_s": bench_kernel.yardstick_s(cpu), "yardstick_two_threads_s": bench_kernel.yardstick_s(None),
            "fowt_paper_one_core_s": bench_kernel.one_core_s("paper", 32, 2, cpu)}


def report_kernel(figures: dict[str, float], records: list[dict]) -> None:
    """The yardstick beside the runs: its 10,000-trial simulation time on the cores, and each run's
    per-block overhead: the block jobs' wall time beyond fowt's kernel time for their trials,
    relative to that kernel time. (Wall, not the benchmark files' CPU time: Snakemake samples that
    and misses most of a job's; each job has a core of its own.)"""
    cores = records[0]["cores"]
    print(f"\nyardstick (../shared/perf/limit_bench.py): {figures['yardstick_one_core_s']:.4f} s per trajectory on 1 core, "
          f"{figures['yardstick_two_threads_s']:.4f} s on 2 threads; fowt paper kernel {figures['fowt_paper_one_core_s']:.4f} s "
          f"on 1 core ({figures['fowt_paper_one_core_s'] / figures['yardstick_one_core_s']:.2f} x)")
    print(f"  the yardstick's kernel alone for {FULL_TRIALS} trials on {cores} cores: "
          f"{FULL_TRIALS * figures['yardstick_one_core_s'] / cores / 60:.1f} min")
    for record in records:
        blocks = next((v for k, v in record["rules"].items() if k.endswith("simulate_block")), None)
        if not blocks or not record.get("block_size"):
            continue
        trials = record["n_trials"]
        kernel = trials * figures["fowt_paper_one_core_s"]
        overhead = blocks["total_s"] - kernel
        print(f"  {record['label']}: {int(blocks['jobs'])} blocks of {record['block_size']} trials, {blocks['total_s']:.0f} s; "
              f"kernel {kernel:.0f} s; beyond it {overhead / blocks['jobs']:.1f} s per block = "
              f"{100 * overhead / kernel:.1f} % of the kernel time (target <= 10 %)")


def report_scaling(records: list[dict]) -> None:
    """Least-squares wall = intercept + slope × trials over the runs, and its projection to 100,000 trials."""
    import numpy as np

    trials = np.array([r["n_trials"] or 0 for r in records], dtype=float)
    wall = np.array([r["wall_s"] for r in records])
    slope, intercept = np.polyfit(trials, wall, 1)
    print(f"\ncost in trials over {', '.join(f'{int(n):,}' for n in trials)}: wall = {intercept:.1f} s + "
          f"{slope:.4f} s x trials; 100,000 trials: {(intercept + slope * 100_000) / 3600:.2f} h")
    (OUTPUT / "scaling.json").write_text(json.dumps(
        {"trials": trials.tolist(), "wall_s": wall.tolist(), "slope_s_per_trial": slope, "intercept_s": intercept,
         "projected_100000_s": intercept + slope * 100_000}, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.trials:
        records = [run_pipeline(args, [*args.config, f"n_trials={n}"], f"{args.label or 'default'}-{n}")
                   for n in args.trials]
    else:
        records = [run_pipeline(args, args.config)]
    figures = None if args.no_yardstick else kernel_figures()
    if figures:
        report_kernel(figures, records)
    if len(records) > 1:
        report_scaling(records)
    return max(r["exit_code"] for r in records)


if __name__ == "__main__":
    raise SystemExit(main())
