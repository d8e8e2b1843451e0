# Paths and settings shared by the stages, all derived from the validated STUDY (fowt.pipeline.config)
# and the products registry (fowt.pipeline.products: every product's path under results/ is there).
#
# A simulation block's path holds the simulation hash: the SHA-256 of exactly what changes a
# trajectory (resolved physics, environment, time grid, seed root, wave-phase method, rotor-table
# content). Trial count, block size and analysis settings are not in it, so
#   - a physics / environment / run / seed / rotor change gives new block paths (re-simulation);
#   - more trials add block paths (the existing ones are kept);
#   - analysis settings are parameters of the analysis rules only.
# Blocks are named by their trial range, so a short last block [s, N) and the full block [s, s+B)
# that replaces it when N grows are different files.

import base64
import os
import shlex
import sys

import fowt.pipeline.stages
from fowt.analysis.criteria import FAMILIES  # the re-run families
from fowt.pipeline import layout, products

from snakemake_interface_executor_plugins.settings import DeploymentMethod

# This study's settings and folders (workflow/study.smk: the module's config).
STUDY = config["study"]
RESULTS = config["results"]
LOGS = config["logs"]
BENCH = f"{LOGS}/benchmarks"
ENV = "../../envs/fowt.yaml"
REPORT = "../report"  # captions of `snakemake --report`, relative to this folder

SIM_HASH = STUDY.simulation_hash


def result(name, **fields):
    """Product ``name``'s path (fowt.pipeline.products) under results/: the simulation hash and
    ``fields`` filled in, the other fields left as wildcards (``{event}``, ``{start}``, ...)."""
    return f"{RESULTS}/{products.pattern(name, simulation_hash=SIM_HASH, ensemble_key=STUDY.ensemble_key, **fields)}"


SIM_SPEC = result("simulation_spec")
ROTOR_COPY = result("rotor_table", sha256=STUDY.rotor.sha256, suffix=STUDY.rotor.suffix)
SEEDS = result("seeds")
ENSEMBLE = result("ensemble")
ENSEMBLE_MANIFEST = result("ensemble_manifest")
BLOCKS = [result("block", start=start, stop=stop) for start, stop in STUDY.blocks()]
CATALOG = result("catalog")
#: Every study-wide product (rule all), and those the catalog lists (all of them but itself).
STUDY_PRODUCTS = [result(product.name) for product in layout.made_products(STUDY)]
CATALOGUED = [path for path in STUDY_PRODUCTS if path != CATALOG]


def json_param(value):
    """A stage's settings as one canonical JSON string (a Snakemake param: its change re-runs the rule)."""
    return fowt.pipeline.config.canonical_json(value)


# The ensemble's consumers take its manifest as an `ancient` input (the store's path as a param).
# The manifest is named by what decides the ensemble's blocks (STUDY.ensemble_key: the
# simulation, the trials, their blocks), and the ensemble stage removes every other manifest: an ensemble rebuilt
# from the same blocks (deleted, corrupted, a block re-simulated) leaves that file in place and
# re-runs nothing downstream, while other trials or another simulation need another manifest,
# which is then missing, and re-run them (docs/pipeline.md, "What re-runs").
ENSEMBLE_INPUT = ancient(ENSEMBLE_MANIFEST)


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


def event_products(name, categories):
    """Product ``name`` of each flagged event of ``categories`` (e.g. every spectra.nc to gather)."""
    return [result(name, event=event) for event in flagged_events(categories)]


def spectra_inputs(wildcards):
    """The per-event spectra the `spectra` store gathers: one per event of analysis.spectra.categories."""
    return event_products("event_spectra", STUDY.spectra.categories)


def reruns_inputs(wildcards):
    """The per-event verdicts the `reruns` store gathers: one per event of analysis.reruns.categories."""
    return event_products("event_verdict", STUDY.reruns.categories)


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


# A block or ensemble whose files no longer match the checksums recorded when it was written is
# removed before planning, so that Snakemake makes it again instead of serving it.
from fowt import store as _store

# The ensemble goes with a removed block: Snakemake does not remake an input of an up-to-date output.
_removed = _store.discard_corrupted(BLOCKS)
if _removed and os.path.isdir(ENSEMBLE) and _store.written_by_fowt(ENSEMBLE):
    _store.shutil.rmtree(ENSEMBLE)
    _removed.append(f"{ENSEMBLE}: built from a removed block; removed, to be made again")
for _line in [*_removed, *_store.discard_corrupted([ENSEMBLE])]:
    print(f"fowt: warning: {_line}", file=sys.stderr)


# Snakemake marks a job's output incomplete when the job starts and unmarks it when it sees the job
# finish; a run interrupted in between (Ctrl-C, kill -9) leaves the mark on a block whose writer had
# already renamed it into place. A block exists under its final name only once complete (atomic
# write) and its checksums say it is intact, so such a mark is lifted: the plain command resumes
# and keeps the block, instead of asking for --rerun-incomplete and re-simulating it.
def _incomplete_mark(path):
    """Snakemake 9's record of ``path`` in .snakemake/incomplete (persistence.file._record_path)."""
    folder = os.path.join(".snakemake", "incomplete")
    max_len = os.pathconf(folder, "PC_NAME_MAX") if os.path.isdir(folder) else 255
    name = base64.urlsafe_b64encode(str(path).encode()).decode()
    pieces = [name[i : i + max_len - 1] for i in range(0, len(name), max_len - 1)]
    return os.path.join(folder, *["@" + piece for piece in pieces[:-1]], pieces[-1])


for _block in BLOCKS:
    _mark = _incomplete_mark(_block)
    if os.path.isfile(_mark) and os.path.isdir(_block) and _store.has_checksums(_block) and not _store.verify_store(_block):
        os.remove(_mark)
