"""The study config as one typed model: every key, its default, range and description, and the rules
that relate keys, next to the fields.

:class:`StudyConfig` is a pydantic model of the config file (``config/config.yaml`` and its
variants). The JSON schema ``fowt/data/config.schema.yaml`` is generated from it
(:mod:`fowt.pipeline.schema`); :func:`fowt.pipeline.config.validate_config` validates with it and
reports the first error in one line.

Single sources: the settings the library types itself (:class:`~fowt.model.physics.Physics`,
:class:`~fowt.inputs.environment.Environment`, :class:`~fowt.model.run.RunSettings`,
:class:`~fowt.analysis.criteria.EventCriteria`, :class:`~fowt.analysis.criteria.AttributionRule`)
give their fields, defaults and own checks (models generated in :mod:`fowt.pipeline.library`); the
analyses' other defaults come from :mod:`fowt.analysis.defaults`, which their functions use too,
and the kernel's limits from :mod:`fowt.model.kernel.layout`.

What changes a trajectory is hashed (:attr:`StudyConfig.simulation_hash`): the resolved physics,
the environment, the time grid, the seed root, the wave-phase method and the rotor table's
*content*. Trial count, block size, threads and the analysis settings are not in it.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field, PlainValidator, PrivateAttr, ValidationInfo, model_validator

from fowt.analysis import defaults
from fowt.analysis.criteria import CATEGORIES, AttributionRule, EventCriteria
from fowt.errors import FowtInputError
from fowt.inputs.environment import Environment
from fowt.inputs.waves import DEFAULT_PHASE_METHOD, PHASE_METHODS
from fowt.model.limits import DERIVATIVE_GAIN, DIVERGED_MODES
from fowt.model.physics import PRESETS, Physics, effective_physics, preset
from fowt.model.rotor import grid_is_fine, read_rotor_grid
from fowt.model.rotor_sources import DEFAULT_ROTOR_TABLE, ROTOR_TABLE_CHOICES, RotorSource
from fowt.model.run import RunSettings
from fowt.pipeline.fields import (
    BuiltBy,
    Integer,
    Number,
    RuleError,
    Section,
    build_dataclass,
    fail,
    library_call,
    prefixed,
    unique_list,
    whole_steps,
)
from fowt.pipeline.hashing import BLOCK_FORMAT, block_ranges, config_hash, plain
from fowt.pipeline.tails_settings import TailsSettings, TailsStage, content_label, tails_stage
from fowt.pipeline.library import (
    PHYSICS_OVERRIDE_KEYS,
    AttributionFields,
    CriteriaFields,
    EnvironmentFields,
    PhysicsOverrides,
    RunFields,
    Variable,
)

MAX_TRIALS = 1_000_000
#: a chunk this long holds any run's whole output (20 days at 0.5 s)
MAX_TIME_CHUNK = 4_000_000
MAX_SEED = 2**128 - 1
MAX_BINS = 100_000
WAVE_PHASES: tuple[str, ...] = PHASE_METHODS
HEAVE_PITCH_MODES: tuple[str, ...] = defaults.PDF_MODES

Category = Literal[tuple(CATEGORIES)]  # type: ignore[valid-type]


def _overrides(model: Any) -> dict[str, Any]:
    return model.given()


def _rotor_source(value: Any, info: ValidationInfo) -> RotorSource:
    """``rotor_table``: a bundled table's name or a file (relative to the context's ``base_dir``)."""
    if not isinstance(value, str) or not value.strip():
        raise fail((), value, f"use {ROTOR_TABLE_CHOICES}")
    try:
        return RotorSource.resolve(value, (info.context or {}).get("base_dir"))
    except FowtInputError as exc:
        raise RuleError((), str(exc)) from None


# ----------------------------------------------------------------------------------------------
# The analyses' settings
# ----------------------------------------------------------------------------------------------


class _Analysis(Section):
    """An analysis section; :meth:`check_run` relates it to the study's time grid."""

    def check_run(self, run: RunSettings) -> None:
        """Raise a config error (path relative to the section) unless the section fits ``run``."""


def _check_stride(stride: int, run: RunSettings) -> None:
    if stride > run.n_outputs:
        raise fail(("stride",), stride, f"use at most the number of output samples per trial ({run.n_outputs})")


class BandsSettings(_Analysis):
    percentiles: unique_list(Annotated[Number, Field(ge=0, le=100)], min_length=1) = Field(  # type: ignore[valid-type]
        description="Across-ensemble percentiles at each time (percent).")


class DistributionSettings(_Analysis):
    bins: Integer = Field(ge=1, le=MAX_BINS, description="Histogram bins.")
    stride: Integer = Field(ge=1, description="Pooled states use every stride-th output sample.")

    def check_run(self, run: RunSettings) -> None:
        _check_stride(self.stride, run)


class SteadySettings(_Analysis):
    """Steady (constant wind, still water) validation runs, at the study's dt and output step."""

    duration_s: Number = Field(gt=0, description="Length of each steady run (s), nothing discarded.")
    window_s: Number = Field(gt=0, description="Summaries (means, stds) over the last window_s seconds.")

    @model_validator(mode="after")
    def _window(self) -> SteadySettings:
        if self.window_s > self.duration_s:
            raise fail(("window_s",), self.window_s, f"it must be at most analysis.steady.duration_s ({self.duration_s:g} s)")
        return self

    def check_run(self, run: RunSettings) -> None:
        for unit, step in (("run.dt_s", run.dt_s), ("run.output_dt_s", run.output_dt_s)):
            if not whole_steps(self.duration_s, step):
                raise fail(("duration_s",), self.duration_s, f"it must be a whole number of steps of {unit} ({step:g} s)")
        library_call(lambda: RunSettings(duration_s=self.duration_s, spin_up_s=0.0, dt_s=run.dt_s, output_dt_s=run.output_dt_s))


class KdSweepSettings(_Analysis):
    """Derivative-gain sweep, np.linspace(kd_min, kd_max, kd_count), one run of duration_s each."""

    kd_min: Number = Field(ge=DERIVATIVE_GAIN[0], le=DERIVATIVE_GAIN[1], description="Smallest K_d of the sweep.")
    kd_max: Number = Field(ge=DERIVATIVE_GAIN[0], le=DERIVATIVE_GAIN[1], description="Largest K_d of the sweep.")
    kd_count: Integer = Field(ge=1, le=10_000)
    duration_s: Number = Field(gt=0)

    @model_validator(mode="after")
    def _range(self) -> KdSweepSettings:
        if self.kd_max < self.kd_min or (self.kd_count > 1 and self.kd_max == self.kd_min):
            raise fail(("kd_max",), self.kd_max, f"it must be greater than analysis.kd_sweep.kd_min ({self.kd_min:g})")
        return self

    def check_run(self, run: RunSettings) -> None:
        if not whole_steps(self.duration_s, run.dt_s):
            raise fail(("duration_s",), self.duration_s, f"it must be a whole number of steps of run.dt_s ({run.dt_s:g} s)")

    @property
    def kd_values(self) -> np.ndarray:
        return np.linspace(self.kd_min, self.kd_max, self.kd_count)


class ExtremesSettings(_Analysis):
    """Per-trial maxima and minima of every variable, the co-occurrence table, and GEV fits with
    bootstrap intervals (fowt.analysis.extremes)."""

    variables: unique_list(Variable, min_length=1) = Field(  # type: ignore[valid-type]
        description="Variables whose per-trial maxima and minima get a GEV fit and a figure.")
    n_boot: Integer = Field(ge=0, le=100_000, description="Bootstrap refits per GEV fit (0 = no intervals).")
    seed: Integer = Field(defaults.BOOTSTRAP_SEED, ge=0, le=2**63 - 1, description="Seed of the bootstrap resampling.")
    return_periods: unique_list(Annotated[Number, Field(gt=1)], min_length=1) = Field(  # type: ignore[valid-type]
        defaults.RETURN_PERIODS, description='"Once in N trials" return levels, N > 1.')
    confidence: Number = Field(defaults.CONFIDENCE, gt=0, lt=1, description="Level of the bootstrap intervals.")


class HeavePitchSettings(_Analysis):
    """Heave-pitch binned scatter both ways, Pearson r, and conditional PDFs (fowt.analysis.heave_pitch)."""

    bins: Integer = Field(ge=1, le=MAX_BINS, description="Equal intervals of the binned variable.")
    stride: Integer = Field(ge=1, description="Pooled samples are every stride-th output sample.")
    pdf_bins: Integer = Field(
        None, ge=1, le=MAX_BINS, description="Histogram bins of the conditional PDFs (default: bins).",
        json_schema_extra=lambda schema: schema.pop("default", None))
    pdf_mode: Literal[HEAVE_PITCH_MODES] = Field(  # type: ignore[valid-type]
        defaults.PDF_MODE,
        description="Extremes: each trial's max/min (trial) or the pooled samples beyond the tail quantiles (threshold).")
    tail: Number = Field(defaults.PDF_TAIL, gt=0, lt=0.5, description="Tail fraction of pdf_mode threshold.")

    @model_validator(mode="before")
    @classmethod
    def _pdf_bins_default_to_bins(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("pdf_bins") is None and "bins" in data:
            return {**data, "pdf_bins": data["bins"]}
        return data

    def check_run(self, run: RunSettings) -> None:
        _check_stride(self.stride, run)


class EventsSettings(_Analysis):
    """Flagged events (fowt.analysis.events; every criterion and its reason in docs/events.md).
    Detection is a checkpoint of the pipeline."""

    top_k: Integer = Field(ge=1, le=1000, description="At most this many events per category (the highest scores).")
    criteria: Annotated[
        Mapping[str, Any], BuiltBy(CriteriaFields, build_dataclass(EventCriteria, "event criteria", EventCriteria.to_dict))
    ] = Field(default_factory=dict)

    def event_criteria(self) -> EventCriteria:
        return EventCriteria.from_mapping(self.criteria)


class SpectraSettings(_Analysis):
    """Wind and wave amplitude spectra of each flagged event's window against a calm window of the
    same trial (fowt.analysis.spectra)."""

    categories: unique_list(Category) = Field(  # type: ignore[valid-type]
        description="Event categories whose events get spectra (empty = none).")
    max_frequency_hz: Number = Field(
        defaults.MAX_FREQUENCY_HZ, gt=0,
        description="Highest frequency stored (Hz).")


class RerunsSettings(_Analysis):
    """Controlled re-runs of flagged events (same wind / same waves) and of a sample of trials, and
    the wind-versus-wave attribution with intervals (fowt.analysis.reruns, fowt.analysis.attribution)."""

    realizations: Integer = Field(
        defaults.REALIZATIONS, ge=2, le=1000,
        description="R, the members of each random re-run family per event (the intervals narrow as R grows).")
    categories: unique_list(Category) = Field(  # type: ignore[valid-type]
        description="Event categories whose events are re-run (empty = none).")
    population_trials: Integer = Field(
        defaults.POPULATION_TRIALS, ge=2, le=1_000_000,
        description="Trials sampled for the ensemble's attribution, each re-run with its wind and with its "
                    "waves (at most the ensemble's trials); also the baseline trials of the events' scalar measures.")
    attribution: Annotated[
        Mapping[str, Any], BuiltBy(AttributionFields, build_dataclass(AttributionRule, "attribution rule", dataclasses.asdict))
    ] = Field(default_factory=dict)

    def attribution_rule(self) -> AttributionRule:
        return AttributionRule(**self.attribution)


class LoadsSettings(_Analysis):
    """Damage-equivalent loads per trial by rainflow counting, their distribution and GEV return
    levels (fowt.analysis.loads): DEL = (sum n_i S_i^m / reference_cycles)^(1/m)."""

    channels: unique_list(Variable, min_length=1) = Field(  # type: ignore[valid-type]
        ("tendon_tension",), description="Load channels (tendon_tension: the mean axial tension per tendon).")
    wohler_exponent: Number = Field(4.0, gt=0, le=20, description="Wöhler (S-N curve) exponent m.")
    reference_cycles: Number = Field(
        1500.0, gt=0, description="Reference cycle count of the DEL (1500: 1 Hz over the study's 1500 s trials).")
    bins: Integer = Field(40, ge=1, le=MAX_BINS, description="Histogram bins of the per-trial DELs.")
    n_boot: Integer = Field(200, ge=0, le=100_000, description="Bootstrap refits of the DELs' GEV fit (0 = none).")
    return_periods: unique_list(Annotated[Number, Field(gt=1)], min_length=1) = Field(  # type: ignore[valid-type]
        defaults.RETURN_PERIODS, description='"Once in N trials" return levels of the DEL, N > 1.')


class AnalysisSettings(Section):
    """Settings of the analyses; changing them never re-runs a simulation."""

    bands: BandsSettings
    distributions: DistributionSettings
    steady: SteadySettings
    kd_sweep: KdSweepSettings
    extremes: ExtremesSettings
    heave_pitch: HeavePitchSettings
    events: EventsSettings
    spectra: SpectraSettings
    reruns: RerunsSettings
    loads: LoadsSettings = Field(default_factory=LoadsSettings)
    tails: TailsSettings = Field(default_factory=TailsSettings)


ANALYSIS_KEYS = tuple(AnalysisSettings.model_fields)

# ----------------------------------------------------------------------------------------------
# Several studies in one workflow
# ----------------------------------------------------------------------------------------------

#: A study's name: its folder under results/ and logs/, and the prefix of its rules.
STUDY_NAME_PATTERN = r"^[a-z][a-z0-9_]{0,39}$"
#: Names a study cannot take: the comparison's folder beside the studies' folders, and every
#: top-level name of a one-study results folder (so that neither layout can overwrite the other).
RESERVED_STUDY_NAMES: tuple[str, ...] = ("comparison", "blocks", "catalog", "events", "extremes", "figures",
                                         "inputs", "loads", "studies", "tails")
#: What a study can change; everything else (trials, seeds, time grid, analyses) is shared, so
#: that trial i of every study draws the same wind and wave streams and differences are paired.
STUDY_VARIANT_KEYS: tuple[str, ...] = ("preset", "physics_overrides", "environment", "rotor_table")
#: The groups of findings a comparison can cover (fowt.analysis.compare).
COMPARISON_GROUPS: tuple[str, ...] = ("bands", "extremes", "heave_pitch", "events", "attribution", "loads")


class StudyVariant(Section):
    """One named study: what differs from the config's own settings. ``physics_overrides`` and
    ``environment`` are merged key by key over the config's; ``preset`` and ``rotor_table`` replace them."""

    description: str = Field("", max_length=200, description="One line shown in the comparison and the dashboard.")
    preset: Literal[tuple(PRESETS)] | None = Field(  # type: ignore[valid-type]
        None, description="Physics preset of this study (default: the config's preset).")
    physics_overrides: Mapping[str, Any] = Field(
        default_factory=dict, description="Physics settings on top of the preset, merged over the config's physics_overrides.")
    environment: Mapping[str, Any] = Field(
        default_factory=dict, description="Environment settings merged over the config's environment.")
    rotor_table: str | None = Field(None, description="Rotor table of this study (default: the config's).")

    def given(self) -> dict[str, Any]:
        """The keys this study sets, as config values (merged over the config by fowt.pipeline.config)."""
        return {key: getattr(self, key) for key in STUDY_VARIANT_KEYS if key in self.model_fields_set}


class ComparisonSettings(Section):
    """How the studies of a multi-study config are compared (fowt.analysis.compare, docs/comparison.md)."""

    baseline: str | None = Field(
        None, description="The study every other one is compared with (default: the first of studies).")
    findings: unique_list(Literal[COMPARISON_GROUPS]) = Field(  # type: ignore[valid-type]
        COMPARISON_GROUPS, description="Groups of findings compared; only their products are made for the comparison.")
    study_products: bool = Field(
        True, description="Make every study's full set of products (true) or only what the comparison reads (false).")
    n_boot: Integer = Field(200, ge=0, le=100_000, description="Paired bootstrap resamples of the trials (0 = no intervals).")
    confidence: Number = Field(defaults.CONFIDENCE, gt=0, lt=1, description="Level of the paired intervals.")
    tolerance: Number = Field(
        0.1, ge=0, lt=10, description="A finding survives when its relative change is within this (or its interval holds 0).")
    seed: Integer = Field(defaults.BOOTSTRAP_SEED, ge=0, le=2**63 - 1, description="Seed of the bootstrap resampling.")


class DesignLoadGrid(Section):
    """A design-load-case sweep (IEC 61400-3 DLC 1.x style): one study per combination of mean
    wind speed, turbulence class and sea state, named ``u<speed>_<class>_<sea>`` (e.g. ``u12_a_calm``)."""

    mean_wind_mps: unique_list(Annotated[Number, Field(ge=3, le=50)], min_length=1) = Field(  # type: ignore[valid-type]
        description="Mean hub wind speeds (m/s).")
    turbulence_class: unique_list(Literal["A", "B", "C"], min_length=1) = Field(  # type: ignore[valid-type]
        ("B",), description="IEC normal-turbulence classes.")
    sea_states: Mapping[str, Mapping[str, Any]] = Field(
        default_factory=lambda: {"wind": {}},
        description="Named sea states: environment settings (significant_wave_height_m, peak_period_s, "
        "peak_enhancement, or wave_reference_wind_mps); {} is the sea of the mean wind.")

    @model_validator(mode="after")
    def _sea_names(self) -> DesignLoadGrid:
        for name in self.sea_states:
            if not re.match(r"^[a-z][a-z0-9]{0,15}$", name):
                raise fail(("sea_states", name), name, "use a name of 1-16 lower-case letters and digits, starting with a letter")
        return self

    def studies(self) -> dict[str, StudyVariant]:
        """Every combination as a study (wind speed, then class, then sea state, in the order given)."""
        points = {}
        for speed in self.mean_wind_mps:
            for turbulence in self.turbulence_class:
                for sea, settings in self.sea_states.items():
                    name = f"u{speed:g}_{turbulence.lower()}_{sea}".replace(".", "p")
                    environment = {"mean_wind_mps": speed, "turbulence_class": turbulence, **settings}
                    points[name] = StudyVariant(
                        description=f"{speed:g} m/s, class {turbulence}, sea {sea}", environment=environment)
        return points


def _study_names(studies: Mapping[str, StudyVariant]) -> Mapping[str, StudyVariant]:
    for name in studies:
        if not re.match(STUDY_NAME_PATTERN, name) or name in RESERVED_STUDY_NAMES:
            raise fail((name,), name, "use a name of 1-40 lower-case letters, digits and underscores, starting "
                       f"with a letter, other than {', '.join(RESERVED_STUDY_NAMES)}")
    return studies


# ----------------------------------------------------------------------------------------------
# The study
# ----------------------------------------------------------------------------------------------


class StudyConfig(Section):
    """The configuration of `snakemake` runs of the fowt pipeline (config/config.yaml and its
    variants), validated by fowt.pipeline.config.validate_config: the keys, types and ranges
    below and the rules relating them (e.g. the spin-up must be shorter than the run). Unknown keys
    are errors."""

    n_trials: Integer = Field(ge=1, le=MAX_TRIALS, description="Number of stochastic trials (trajectories), trials 0 .. n_trials-1.")
    block_size: Integer = Field(
        ge=1, le=MAX_TRIALS,
        description="Trials per simulation job (one block store each); block k holds trials k*B .. (k+1)*B-1.")
    chunk_size: Integer | None = Field(
        None, ge=1, le=MAX_TRIALS,
        description="Trials per Zarr chunk along `trial` (and per batch a job simulates at once, which bounds "
        "its memory): a divisor of block_size; null, or at least block_size, is one chunk per block. Not hashed.")
    time_chunk: Integer = Field(
        256, ge=1, le=MAX_TIME_CHUNK,
        description="Output samples per Zarr chunk along `time`. The one pass of the ensemble's reductions holds "
        "every trial of one such range of every variable (n_trials x time_chunk x 12 x 4 bytes: 123 MB at 10,000 "
        "trials and 256): lower it for much larger ensembles. Not hashed.")
    seed_root: Integer = Field(ge=0, le=MAX_SEED, description="Root of the SeedSequence; trial i's streams depend on (seed_root, i) alone.")
    preset: Literal[tuple(PRESETS)] = Field(description="Physics preset.")  # type: ignore[valid-type]
    physics_overrides: Annotated[
        Annotated[Mapping[str, Any], BuiltBy(PhysicsOverrides, _overrides)] | None, AfterValidator(lambda given: given or {})
    ] = Field(default_factory=dict)
    wave_phases: Literal[WAVE_PHASES] = Field(  # type: ignore[valid-type]
        DEFAULT_PHASE_METHOD,
        description="How wave phases are drawn; numpy-legacy reproduces the authors' published seeds (Q14).")
    rotor: Annotated[RotorSource, PlainValidator(_rotor_source, json_schema_input_type=str)] = Field(
        DEFAULT_ROTOR_TABLE, alias="rotor_table",
        description="A bundled rotor table by name: aerodyn (the authors' AeroDyn table, the default) or rosco "
        "(ROSCO's NREL-5MW table); or the path of a .txt (ROSCO) or .nc (AeroDyn layout) table, relative to the "
        "working directory. Its content (SHA-256) is part of the simulation hash.",
        json_schema_extra={"x-allowed": ROTOR_TABLE_CHOICES})
    environment: Annotated[Environment, BuiltBy(EnvironmentFields, build_dataclass(Environment))]
    run: Annotated[RunSettings, BuiltBy(RunFields, build_dataclass(RunSettings))]
    threads: Integer = Field(
        1, ge=1, le=1024, description="Numba threads per simulation job (Snakemake runs cores/threads jobs at once).")
    diverged_trials: Literal[DIVERGED_MODES] = Field(  # type: ignore[valid-type]
        "stop", description="A trial that leaves the model's envelope stops its job with an error naming it (stop), "
        "or is excluded: its values NaN, its trial and reason in the store, left out of every statistic (exclude). "
        "Not part of the simulation hash: a block is the same either way unless a trial diverged.")
    allow_foreign_results: bool = Field(
        False, description="Start the study even if results/ (results/<name>/ of several studies) holds files "
        "fowt did not write (false: the run is refused, naming a few; a study may replace or delete what is in "
        "its results folder). Not hashed.")
    analysis: AnalysisSettings
    studies: Annotated[Mapping[str, StudyVariant], AfterValidator(_study_names)] = Field(
        default_factory=dict,
        description="Several studies in one workflow (docs/studies.md): name -> what differs from the settings above "
        f"({', '.join(STUDY_VARIANT_KEYS)}). Each study gets results/<name>/ and the same seeds for trial i. "
        "Empty: the one study of this config, in results/.")
    grid: DesignLoadGrid | None = Field(
        None, description="A design-load-case sweep expanded into studies (docs/studies.md), after those of studies.")
    comparison: ComparisonSettings = Field(default_factory=ComparisonSettings)

    _physics_requested: Physics = PrivateAttr()
    _physics: Physics = PrivateAttr()

    @model_validator(mode="after")
    def _resolve(self) -> StudyConfig:
        """The physics of the preset and overrides, then as integrated with the rotor table; the
        analyses against the time grid."""
        try:
            self._physics_requested = library_call(
                lambda: preset(self.preset, **self.physics_overrides), "physics", PHYSICS_OVERRIDE_KEYS)
        except RuleError as exc:
            raise prefixed(("physics_overrides",), exc) from None
        try:
            table_is_fine = grid_is_fine(*read_rotor_grid(self.rotor.file()))
        except FowtInputError as exc:
            raise RuleError(("rotor_table",), str(exc)) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise fail(("rotor_table",), self.rotor.label, f"the file cannot be read as a rotor table ({exc})") from None
        self._physics = effective_physics(self._physics_requested, table_is_fine)
        if self.block_size % self.trials_per_chunk:
            raise fail(("chunk_size",), self.chunk_size,
                       f"use a divisor of block_size ({self.block_size}), or null for one chunk per block")
        declared = self.declared_studies()
        baseline = self.comparison.baseline
        if baseline is not None and baseline not in declared:
            raise fail(("comparison", "baseline"), baseline,
                       f"use one of the studies ({', '.join(declared) or 'none declared'})")
        for name in ANALYSIS_KEYS:
            try:
                getattr(self.analysis, name).check_run(self.run)
            except RuleError as exc:
                raise prefixed(("analysis", name), exc) from None
        return self

    def declared_studies(self) -> dict[str, StudyVariant]:
        """The studies of ``studies`` and then those of ``grid``, by name (empty: one unnamed study)."""
        declared = dict(self.studies)
        for name, point in (self.grid.studies() if self.grid else {}).items():
            if name in declared:
                raise fail(("grid",), name, f"the grid point {name!r} has the name of a study of studies; rename one")
            declared[name] = point
        return declared

    # -- the resolved study -----------------------------------------------------------------------

    @property
    def physics(self) -> Physics:
        """The physics actually integrated: the preset with the overrides, resolved against the rotor
        table (:func:`~fowt.model.physics.effective_physics`). The simulation hash covers this."""
        return self._physics

    @property
    def physics_requested(self) -> Physics:
        """The preset with the overrides, as the config asks for them."""
        return self._physics_requested

    def physics_adjustments(self) -> dict[str, Any]:
        """The settings the rotor table overrules, with their requested values (empty: none)."""
        return {
            f.name: getattr(self._physics_requested, f.name)
            for f in dataclasses.fields(Physics)
            if getattr(self._physics_requested, f.name) != getattr(self._physics, f.name)
        }

    def warnings(self) -> list[str]:
        """One line per setting that is not integrated as requested."""
        return [
            f"physics: {name}: {value!r} is not what is integrated with rotor table {self.rotor.label}; "
            f"{getattr(self._physics, name)!r} is (on a coarse table nearest-neighbour lookup would be an "
            "artefact of the grid)"
            for name, value in self.physics_adjustments().items()
        ]

    @property
    def bands(self) -> BandsSettings:
        return self.analysis.bands

    @property
    def distributions(self) -> DistributionSettings:
        return self.analysis.distributions

    @property
    def steady(self) -> SteadySettings:
        return self.analysis.steady

    @property
    def kd_sweep(self) -> KdSweepSettings:
        return self.analysis.kd_sweep

    @property
    def extremes(self) -> ExtremesSettings:
        return self.analysis.extremes

    @property
    def heave_pitch(self) -> HeavePitchSettings:
        return self.analysis.heave_pitch

    @property
    def events(self) -> EventsSettings:
        return self.analysis.events

    @property
    def spectra(self) -> SpectraSettings:
        return self.analysis.spectra

    @property
    def reruns(self) -> RerunsSettings:
        return self.analysis.reruns

    # -- blocks ---------------------------------------------------------------------------------

    @property
    def trials_per_chunk(self) -> int:
        """Trials per Zarr chunk (and per simulated batch) of a block: ``chunk_size``, at most ``block_size``."""
        return min(self.chunk_size or self.block_size, self.block_size)

    def blocks(self) -> list[tuple[int, int]]:
        """``(start, stop)`` of every block: block k holds trials k·B … min((k+1)·B, N) − 1."""
        return block_ranges(self.n_trials, self.block_size)

    # -- what each stage depends on ---------------------------------------------------------------

    def simulation_spec(self) -> dict[str, Any]:
        """Everything a trajectory depends on (and nothing else): the input of the simulation hash."""
        return {
            "block_format": BLOCK_FORMAT,
            "physics": plain(self.physics),
            "environment": plain(self.environment),
            "run": plain(self.run),
            "seed_root": self.seed_root,
            "wave_phases": self.wave_phases,
            "rotor_table_sha256": self.rotor.sha256,
        }

    @property
    def simulation_hash(self) -> str:
        return config_hash(self.simulation_spec())

    @property
    def ensemble_key(self) -> str:
        """What decides the ensemble's blocks, hashed: the simulation, its trials, their blocks and what
        a diverged trial does. It names the ensemble's manifest, which every consumer of the ensemble
        takes as input: a new key re-runs them (and, the manifest being the ensemble's output, the
        ensemble), the same key does not, even when the ensemble itself is rebuilt."""
        return config_hash({"simulation_hash": self.simulation_hash, "n_trials": self.n_trials,
                            "block_size": self.block_size, "diverged_trials": self.diverged_trials})

    def steady_run(self) -> RunSettings:
        """The steady runs' time grid: the study's dt and output step, the steady duration, no spin-up."""
        return RunSettings(
            duration_s=self.steady.duration_s,
            spin_up_s=0.0,
            dt_s=self.run.dt_s,
            output_dt_s=self.run.output_dt_s,
        )

    def steady_spec(self) -> dict[str, Any]:
        """What the steady runs depend on: physics, rotor table, dt and output step, duration and window."""
        return {
            "physics": plain(self.physics),
            "run": plain(self.steady_run()),
            "window_s": self.steady.window_s,
            "rotor_table_sha256": self.rotor.sha256,
        }

    def kd_sweep_spec(self) -> dict[str, Any]:
        return {
            "physics": plain(self.physics),
            "environment": plain(self.environment),
            "kd_sweep": plain(self.kd_sweep),
            "seed_root": self.seed_root,
            "rotor_table_sha256": self.rotor.sha256,
        }

    # The rare-event analyses read the ensemble only: their settings are all they depend on (besides
    # the ensemble itself, an input of their rules).

    def extremes_spec(self) -> dict[str, Any]:
        return plain(self.extremes)

    def heave_pitch_spec(self) -> dict[str, Any]:
        return plain(self.heave_pitch)

    def events_spec(self) -> dict[str, Any]:
        """What the detection depends on: the resolved criteria and top_k."""
        return {"top_k": self.events.top_k, "criteria": plain(self.events.criteria)}

    def spectra_spec(self) -> dict[str, Any]:
        """What one event's spectra depend on (besides the event and the ensemble)."""
        return {"max_frequency_hz": self.spectra.max_frequency_hz}

    def reruns_spec(self) -> dict[str, Any]:
        """What one event's re-runs and verdict depend on (besides the event, the ensemble and the rotor table)."""
        return {"realizations": self.reruns.realizations, "baseline_trials": self.reruns.population_trials,
                "attribution": plain(self.reruns.attribution), "diverged_trials": self.diverged_trials}

    def population_spec(self) -> dict[str, Any]:
        """What the ensemble's attribution depends on (besides the ensemble and the rotor table)."""
        return {"population_trials": self.reruns.population_trials, "attribution": plain(self.reruns.attribution),
                "diverged_trials": self.diverged_trials}

    def loads_spec(self) -> dict[str, Any]:
        return plain(self.analysis.loads)

    def tails_stage(self) -> TailsStage:
        """The tails stage's settings (``tails/settings.json``): analysis.tails, the integrated physics,
        the environment, the time grid and the rotor table's content (named by it: a renamed file
        re-runs nothing)."""
        return tails_stage(self.analysis.tails, self.physics, self.environment, self.run,
                           content_label(self.rotor.sha256), self.rotor.sha256)

    def study_spec(self) -> dict[str, Any]:
        """The whole resolved study (for provenance, not for paths)."""
        return {
            "n_trials": self.n_trials,
            "block_size": self.block_size,
            "chunk_size": self.trials_per_chunk,
            "time_chunk": self.time_chunk,
            "seed_root": self.seed_root,
            "preset": self.physics.name,
            "physics_overrides": dict(self.physics_overrides),
            "physics": plain(self.physics),
            **({"physics_requested": plain(adjusted)} if (adjusted := self.physics_adjustments()) else {}),
            "environment": plain(self.environment),
            "run": plain(self.run),
            "wave_phases": self.wave_phases,
            "rotor_table": self.rotor.label,
            "rotor_table_sha256": self.rotor.sha256,
            "threads": self.threads,
            "diverged_trials": self.diverged_trials,
            "analysis": {name: plain(getattr(self.analysis, name)) for name in ANALYSIS_KEYS},
        }

    @property
    def study_hash(self) -> str:
        spec = self.study_spec()
        spec.pop("threads")
        spec.pop("rotor_table")
        return config_hash(spec)


TOP_LEVEL_KEYS = tuple(field.alias or name for name, field in StudyConfig.model_fields.items())
