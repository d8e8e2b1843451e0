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
import sys

import fowt.pipeline.stages
from fowt.analysis.criteria import FAMILIES  # the re-run families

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
REPORT = "../report"  # captions of `snakemake --report`, relative to this folder

# The rare-event analyses (docs/events.md). Flagged events are a checkpoint: the per-event jobs
# (spectra, re-runs) are known only once the events table exists (events.smk).
EXTREMES = f"{RESULTS}/extremes.zarr"
GEV_TABLE = f"{RESULTS}/extremes/gev.csv"
COOCCURRENCE = f"{RESULTS}/extremes/cooccurrence.csv"
HEAVE_PITCH = f"{RESULTS}/heave_pitch.zarr"
PITCH_HEAVE = f"{RESULTS}/pitch_heave.zarr"
HEAVE_PITCH_PDFS = f"{RESULTS}/heave_pitch_pdfs.zarr"
EVENTS_TABLE = f"{RESULTS}/events.csv"
EVENT_DIR = f"{RESULTS}/events"  # events/criteria.json, levels.json and one folder per event
SPECTRA = f"{RESULTS}/spectra.zarr"
RERUNS = f"{RESULTS}/reruns.zarr"
VERDICTS = f"{RESULTS}/verdicts.csv"
RERUNS_SUMMARY = f"{RESULTS}/reruns_summary.csv"

#: Every analysis store (rule all and the catalog).
PRODUCTS = [
    f"{RESULTS}/bands.zarr",
    f"{RESULTS}/distributions.zarr",
    f"{RESULTS}/steady.zarr",
    f"{RESULTS}/kd_sweep.zarr",
    EXTREMES,
    HEAVE_PITCH,
    PITCH_HEAVE,
    HEAVE_PITCH_PDFS,
    SPECTRA,
    RERUNS,
]
#: The tables (CSV / JSON) beside them.
TABLES = [GEV_TABLE, COOCCURRENCE, EVENTS_TABLE, VERDICTS, RERUNS_SUMMARY]
#: The paper's figures: one file each, and folders of one figure per variable or event.
FIGURE_FILES = [f"{FIGURES}/{name}.png" for name in ("bands", "distributions", "steady", "kd_sweep", "heave_pitch")]
FIGURE_DIRS = [f"{FIGURES}/{name}" for name in ("gev", "events", "spectra", "reruns")]
CATALOG = f"{RESULTS}/catalog"


def json_param(value):
    """A stage's settings as one canonical JSON string (a Snakemake param: its change re-runs the rule)."""
    return fowt.pipeline.config.canonical_json(value)


# -- the flagged events (a checkpoint, events.smk): input functions reading its table ----------

_EVENT_ROWS = {}


def event_rows():
    """The rows of the checkpoint's events table (read once per version of the file)."""
    path = checkpoints.events.get().output.table
    key = (path, os.stat(path).st_mtime_ns)
    if key not in _EVENT_ROWS:
        _EVENT_ROWS.clear()
        _EVENT_ROWS[key] = fowt.pipeline.stages.read_event_rows(path)
    return _EVENT_ROWS[key]


def flagged_events(categories):
    """The event ids of the table's events in ``categories``, in table order."""
    return [row["event_id"] for row in event_rows() if row["category"] in categories]


def event_param(wildcards):
    """An event's row as canonical JSON (a param: a change of the event re-runs its jobs)."""
    return fowt.pipeline.stages.event_params(event_rows(), wildcards.event)


def spectra_inputs(wildcards):
    """The per-event spectra the `spectra` store gathers: one per event of analysis.spectra.categories."""
    return [f"{EVENT_DIR}/{event}/spectra.nc" for event in flagged_events(STUDY.spectra.categories)]


def reruns_inputs(wildcards):
    """The per-event verdicts the `reruns` store gathers: one per event of analysis.reruns.categories."""
    return [f"{EVENT_DIR}/{event}/verdict.json" for event in flagged_events(STUDY.reruns.categories)]


wildcard_constraints:
    start=r"\d{7}",
    stop=r"\d{7}",
    event=fowt.pipeline.stages.EVENT_ID_PATTERN,


# Every rule calls `fowt` as a shell function bound to the Python that runs this Snakemake (the
# venv of `./dev`, or the job's own interpreter on a cluster node), so the rules never depend on
# the caller's PATH. Under `--sdm conda` the rules run in envs/fowt.yaml, which holds fowt's
# dependencies but not fowt itself: there the env's Python runs fowt from this checkout's src/.
if DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method:
    _SRC = shlex.quote(str(Path(workflow.basedir) / "src"))
    _FOWT = f"export PYTHONPATH={_SRC}${{{{PYTHONPATH:+:$PYTHONPATH}}}}; fowt() {{{{ python -m fowt \"$@\"; }}}}; "
else:
    _FOWT = f"fowt() {{{{ {shlex.quote(sys.executable)} -m fowt \"$@\"; }}}}; "
shell.prefix(f"set -euo pipefail; {_FOWT}")
