# Paths and settings shared by the stages, all derived from the validated STUDY (fowt.config).
#
# A simulation block's path holds the simulation hash: the SHA-256 of exactly what changes a
# trajectory (resolved physics, environment, time grid, seed root, wave-phase method, rotor-table
# content). Trial count, block size and analysis settings are not in it, so
#   - a physics / environment / run / seed / rotor change gives new block paths (re-simulation);
#   - more trials add block paths (the existing ones are kept);
#   - analysis settings are parameters of the analysis rules only.
# Blocks are named by their trial range, so a short last block [s, N) and the full block [s, s+B)
# that replaces it when N grows are different files.

import os
import shlex

from snakemake_interface_executor_plugins.settings import DeploymentMethod

RESULTS = "results"
LOGS = "logs"
BENCH = "logs/benchmarks"
ENV = "../../envs/fowt.yaml"

SIM_HASH = STUDY.simulation_hash
SIM_DIR = f"{RESULTS}/blocks/{SIM_HASH}"
SIM_SPEC = f"{SIM_DIR}/simulation.json"
ROTOR_COPY = f"{RESULTS}/inputs/rotor-{STUDY.rotor.sha256[:16]}{STUDY.rotor.suffix}"
SEEDS = f"{RESULTS}/seeds.csv"
ENSEMBLE = f"{RESULTS}/ensemble.zarr"
BLOCKS = [f"{SIM_DIR}/trials-{start:07d}-{stop:07d}.zarr" for start, stop in STUDY.blocks()]
FIGURES = f"{RESULTS}/figures"
PRODUCTS = [
    f"{RESULTS}/bands.zarr",
    f"{RESULTS}/distributions.zarr",
    f"{RESULTS}/steady.zarr",
    f"{RESULTS}/kd_sweep.zarr",
]
CATALOG = f"{RESULTS}/catalog"


def json_param(value):
    """A stage's settings as one canonical JSON string (a Snakemake param: its change re-runs the rule)."""
    return fowt.config.canonical_json(value)


wildcard_constraints:
    start=r"\d{7}",
    stop=r"\d{7}",


# Under `--sdm conda` the rules run in envs/fowt.yaml, which holds fowt's dependencies but not
# fowt itself: run the stages from this checkout's src/ there.
if DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method:
    _SRC = shlex.quote(str(Path(workflow.basedir) / "src"))
    shell.prefix(
        f"set -euo pipefail; export PYTHONPATH={_SRC}${{{{PYTHONPATH:+:$PYTHONPATH}}}}; "
        'fowt() {{ python -m fowt.stages "$@"; }}; '
    )
