"""The table of stages, and the ``fowt <stage>`` commands generated from it.

Each :class:`Stage` names a command, the plain function it runs, its help and its arguments. An
option is required when the function's parameter has no default; an option left out is not
passed, so the function's own default applies (no default is restated here). Building the
parser checks that the arguments and the function's parameters agree.
"""

from __future__ import annotations

import argparse
import functools
import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fowt.pipeline.stages import (
    analyses,
    attribution,
    catalog,
    check_config,
    comparison,
    events,
    gather,
    loads,
    simulation,
    tails,
)
from fowt.pipeline.stages.common import PROG, run_reporting_errors


@dataclass(frozen=True)
class Argument:
    """One command-line argument: its flag (``--spec-json``) or positional name, and argparse's
    options other than ``required`` and ``default`` (which come from the stage function)."""

    name: str
    options: Mapping[str, Any]

    @property
    def is_option(self) -> bool:
        return self.name.startswith("-")

    @property
    def dest(self) -> str:
        """The function parameter the argument is passed as."""
        return self.options.get("dest", self.name.lstrip("-").replace("-", "_"))


def arg(name: str, **options: Any) -> Argument:
    """``arg("--figure", help=...)``: an :class:`Argument` with argparse's options as keywords."""
    return Argument(name, options)


@dataclass(frozen=True)
class Stage:
    """A ``fowt <name>`` command: the function it calls with its arguments, and its help."""

    name: str
    function: Callable[..., None]
    help: str
    arguments: tuple[Argument, ...]


def percentile_list(text: str) -> list[float]:
    """``"12.5 50 87.5"`` (spaces or commas) as a list of numbers."""
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of numbers") from None


ENSEMBLE = arg("--ensemble", help="results folder, URL or ensemble.zarr")
OUTPUT = arg("--output")
FIGURE = arg("--figure")
THREADS = arg("--threads", type=int)
ROTOR_TABLE = arg("--rotor-table")
EVENTS_TABLE = arg("--events")
CRITERIA = arg("--criteria", help="the detection's criteria.json (provenance)")
FIGURES_DIR = arg("--figures-dir")

STAGES: tuple[Stage, ...] = (
    Stage("check-config", check_config.check_config, "Validate a study config (as Snakemake will) and print a summary.", (
        arg("--configfile", nargs="+", metavar="FILE",
            help="config files merged on top of the full study's config (config/config.yaml)"),
        arg("--config", nargs="+", metavar="KEY=VALUE", help="overrides, e.g. n_trials=40 run.duration_s=100"),
        arg("--schema", metavar="FILE", help="JSON schema (default: the one shipped with fowt)"),
        arg("--json", dest="print_json", action="store_true", help="also print the resolved study as JSON"),
    )),
    Stage("seeds", simulation.seeds, "Write the per-trial seed table (trial, wind_seed, wave_seed) as CSV.", (
        arg("--seed-root", type=int), arg("--n-trials", type=int), OUTPUT,
    )),
    Stage("rotor-table", simulation.rotor_table, "Copy the configured rotor table into the results (content-addressed).", (
        arg("--source", help="a bundled table's name (aerodyn, rosco) or a path"),
        arg("--sha256", help="expected SHA-256 of the file"),
        OUTPUT,
    )),
    Stage("write-json", simulation.write_json, "Write a stage's settings (JSON) to a file.", (
        arg("--json", dest="document", metavar="JSON"), OUTPUT,
    )),
    Stage("simulate-block", simulation.simulate_block, "Simulate trials start..stop-1 into one Zarr block (atomically).", (
        arg("--spec", help="simulation.json written by the pipeline"),
        ROTOR_TABLE,
        arg("--start", type=int),
        arg("--stop", type=int, help="first trial not in the block"),
        OUTPUT,
        THREADS,
        arg("--no-progress", action="store_true"),
    )),
    Stage("ensemble", simulation.ensemble, "Assemble the blocks into one ensemble store (chunked as the blocks) and its manifest.", (
        arg("blocks", nargs="+"),
        arg("--seeds", help="the seeds table to check and store with the trials"),
        OUTPUT,
        arg("--manifest", help="also write what the ensemble holds to this JSON file"),
    )),
    Stage("bands", analyses.bands, "Percentile bands across the ensemble at every time.", (
        ENSEMBLE, arg("--percentiles", type=percentile_list, help="e.g. '12.5 50 87.5'"), OUTPUT, FIGURE,
    )),
    Stage("distributions", analyses.distributions, "Pooled-state and extreme-value distributions.", (
        arg("--ensemble"), arg("--bins", type=int), arg("--stride", type=int), OUTPUT, FIGURE,
    )),
    Stage("steady", analyses.steady, "Steady (constant wind, still water) validation runs.", (
        arg("--spec-json"), ROTOR_TABLE, THREADS, OUTPUT, FIGURE,
    )),
    Stage("kd-sweep", analyses.kd_sweep, "Derivative-gain sweep of the rotor-speed spread.", (
        arg("--spec-json"), ROTOR_TABLE, THREADS, OUTPUT, FIGURE,
    )),
    Stage("extremes", analyses.extremes,
          "Per-trial extremes, the co-occurrence table and GEV fits with bootstrap intervals.", (
        arg("--ensemble"),
        arg("--spec-json", help="variables, n_boot, seed, return_periods, confidence"),
        arg("--output", help="the per-trial extremes store (.zarr)"),
        arg("--gev", help="GEV table (.csv), one row per variable and kind"),
        arg("--cooccurrence", help="co-occurrence table (.csv)"),
        arg("--figures-dir", help="folder of <variable>_<max|min>.png figures (written whole)"),
    )),
    Stage("heave-pitch", analyses.heave_pitch, "Heave-pitch binned scatter both ways and conditional PDFs.", (
        arg("--ensemble"),
        arg("--spec-json", help="bins, stride, pdf_bins, pdf_mode, tail"),
        arg("--output", help="pitch binned by heave (.zarr)"),
        arg("--swapped", help="heave binned by pitch (.zarr)"),
        arg("--pdfs", help="conditional PDFs (.zarr)"),
        FIGURE,
    )),
    Stage("reductions", analyses.reductions,
          "The bands, distributions, extremes and heave-pitch products from one pass over the ensemble.", (
        arg("--ensemble"),
        arg("--spec-json", help="the settings of each, under bands, distributions, extremes, heave_pitch"),
        *(arg(f"--{name}", help=text) for name, text in (
            ("bands", "percentile bands (.zarr)"), ("bands-figure", "their figure"),
            ("distributions", "distributions (.zarr)"), ("distributions-figure", "their figure"),
            ("extremes", "per-trial extremes (.zarr)"), ("gev", "GEV table (.csv)"),
            ("cooccurrence", "co-occurrence table (.csv)"), ("gev-figures", "folder of GEV figures"),
            ("heave-pitch", "pitch binned by heave (.zarr)"), ("pitch-heave", "heave binned by pitch (.zarr)"),
            ("heave-pitch-pdfs", "conditional PDFs (.zarr)"), ("heave-pitch-figure", "their figure"),
        )),
    )),
    Stage("loads", loads.loads, "Damage-equivalent loads per trial (rainflow), their distribution and return levels.", (
        arg("--ensemble"),
        arg("--spec-json", help="channels, wohler_exponent, reference_cycles, bins, n_boot, return_periods"),
        arg("--output", help="the per-trial DELs (.zarr)"),
        arg("--table", help="GEV fits and return levels of the DELs (.csv)"),
    )),
    Stage("tails-figure", tails.tails_figure,
          "The tails figure: the CCDF by subset simulation against brute force and GEV, the tail's wind or waves.", (
        arg("--tails", help="tails.zarr"),
        arg("--extremes", help="the ensemble's extremes.zarr (brute-force CCDF and GEV return levels)"),
        arg("--bands", help="the ensemble's bands.zarr (drawn behind the typical extreme)"),
        OUTPUT,
    )),
    Stage("compare-studies", comparison.compare_studies,
          "Compare each study of a multi-study run with the baseline on the same trials.", (
        arg("--studies", nargs="+", metavar="NAME=FOLDER", help="each study's results folder"),
        arg("--baseline", help="the study the others are compared with"),
        arg("--spec-json", help="findings, n_boot, confidence, tolerance, seed"),
        arg("--table", help="the findings table (.csv)"),
        arg("--summary", help="the findings in plain language (.md)"),
        arg("--headlines", help="the headline numbers of every study (.md)"),
        arg("--figure", help="relative changes with their intervals (.png)"),
        arg("--bands-figure", help="the studies' bands overlaid (.png)"),
    )),
    Stage("studies-catalog", catalog.studies_catalog,
          "The STAC catalog of a multi-study folder: each study's catalog as a child, the comparison as an item.", (
        arg("--results", help="the folder holding studies.json"),
        arg("--manifest", help="studies.json"),
        OUTPUT,
    )),
    Stage("insert-table", comparison.insert_table, "Copy a generated Markdown table into a document, between markers.", (
        arg("--table", help="the generated table (.md)"),
        arg("--document", help="the document (.md) holding the markers"),
        arg("--marker", help="the markers' name: <!-- NAME: generated ... --> ... <!-- /NAME -->"),
    )),
    Stage("events", events.events, "Flag and classify events (at most top_k per category): the events table.", (
        arg("--ensemble"),
        arg("--spec-json", help="top_k and criteria (fowt.analysis.events.EventCriteria fields)"),
        arg("--output", help="the events table (.csv)"),
        arg("--criteria", help="the criteria used (.json)"),
        arg("--levels", help="the pooled normal levels (.json)"),
    )),
    Stage("event-figures", events.event_figures, "One figure per flagged event: its trial against the ensemble bands.", (
        arg("--ensemble"),
        arg("--bands", help="the bands store (results/bands.zarr)"),
        arg("--events", help="the events table"),
        arg("--output-dir", help="folder of <event_id>.png figures (written whole)"),
    )),
    Stage("event-spectra", events.event_spectra, "Wind and wave spectra of one event's window against a calm window.", (
        arg("--ensemble"),
        arg("--event-json", help="the event (trial, category, start_s, end_s, seeds)"),
        arg("--spec-json", help="max_frequency_hz"),
        arg("--output", help="the spectra (.nc; a note when there is no calm window)"),
        FIGURE,
    )),
    Stage("event-reruns", events.event_reruns,
          "Controlled re-runs of one event (every family, one batch), their shares and verdict.", (
        arg("--ensemble"),
        arg("--rotor-table", help="the ensemble's rotor table (its SHA-256 is checked)"),
        arg("--event-json"),
        arg("--spec-json", help="realizations, baseline_trials and attribution (AttributionRule fields)"),
        THREADS,
        arg("--output-dir", help="folder of <family>.nc files"),
        arg("--verdict", help="the verdict (.json)"),
        FIGURE,
    )),
    Stage("spectra-store", gather.spectra_store,
          "Gather the events' spectra into one store (and their figures into one folder).", (
        EVENTS_TABLE,
        CRITERIA,
        arg("--spec-json", help="the spectra settings (provenance)"),
        arg("--output", help="results/spectra.zarr"),
        FIGURES_DIR,
        arg("spectra", nargs="*", help="per-event spectra.nc files (their figure is the spectra.png beside each)"),
    )),
    Stage("reruns-store", gather.reruns_store,
          "Gather the events' re-runs and verdicts: store, verdict table, summary.", (
        EVENTS_TABLE,
        CRITERIA,
        arg("--spec-json", help="the re-run settings (provenance)"),
        arg("--output", help="results/reruns.zarr"),
        arg("--verdict-table", help="one row per event (.csv)"),
        arg("--summary", help="how often the paper's conclusion holds (.csv)"),
        FIGURES_DIR,
        arg("verdicts", nargs="*", help="per-event verdict.json files (their re-runs are in reruns/ beside each)"),
    )),
    Stage("attribution", attribution.attribution,
          "The ensemble's wind / wave / interaction shares from re-runs of sampled trials.", (
        arg("--ensemble"),
        arg("--rotor-table", help="the ensemble's rotor table (its SHA-256 is checked)"),
        arg("--spec-json", help="population_trials and attribution (AttributionRule fields)"),
        THREADS,
        arg("--output", help="results/attribution.zarr"),
        arg("--table", help="the shares (.csv)"),
        FIGURE,
    )),
    Stage("catalog", catalog.catalog, "Write the static STAC catalog of the results.", (
        arg("--results"), arg("--study-json"), OUTPUT,
    )),
)


def _add_arguments(parser: argparse.ArgumentParser, stage: Stage) -> None:
    """The stage's arguments, ``required`` where its function's parameter has no default."""
    parameters = inspect.signature(stage.function).parameters
    given = [argument.dest for argument in stage.arguments]
    if sorted(given) != sorted(parameters):
        raise TypeError(f"stage {stage.name}: arguments {sorted(given)} differ from the parameters of "
                        f"{stage.function.__qualname__} {sorted(parameters)}")
    for argument in stage.arguments:
        options = dict(argument.options)
        if argument.is_option:
            if parameters[argument.dest].default is inspect.Parameter.empty:
                options["required"] = True
            else:
                options["default"] = argparse.SUPPRESS  # left out: the function's default applies
        parser.add_argument(argument.name, **options)


def _run(stage: Stage, args: argparse.Namespace) -> int:
    """Call the stage's function with the arguments given on the command line."""
    given = {argument.dest: getattr(args, argument.dest) for argument in stage.arguments if hasattr(args, argument.dest)}
    return run_reporting_errors(stage.function, given)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add every stage of :data:`STAGES` to the ``fowt`` command's subparsers."""
    for stage in STAGES:
        parser = subparsers.add_parser(stage.name, help=stage.help, description=stage.help)
        _add_arguments(parser, stage)
        parser.set_defaults(func=functools.partial(_run, stage))


def build_parser() -> argparse.ArgumentParser:
    """The parser of the stage commands alone (``python -m fowt.pipeline.stages``)."""
    parser = argparse.ArgumentParser(prog=PROG, description="fowt pipeline stages")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one stage command (``python -m fowt.pipeline.stages COMMAND ...``)."""
    args = build_parser().parse_args(argv)
    return args.func(args)
