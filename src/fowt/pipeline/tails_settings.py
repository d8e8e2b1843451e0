"""The tails stage's settings, typed once: the config section ``analysis.tails`` and the stage's file.

:class:`TailsSettings` is the config section (its defaults are those of the library's
:class:`~fowt.analysis.subset.SubsetSettings` and :mod:`fowt.analysis.tail_attribution`).
:class:`TailsStage` is everything the stage runs on: those settings, the simulation (physics,
environment and time grid in their plain JSON form, :mod:`fowt.spec`) and the rotor table's
checksum. The study writes it (:meth:`fowt.pipeline.study.StudyConfig.tails_stage`, the rule
``tails_settings`` puts it in ``tails/settings.json``), ``fowt tails --settings`` parses it back into
the same model, and ``fowt tails`` without ``--settings`` builds it from its flags: one model on
both sides, nothing re-defaulted on the way.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, model_validator

from fowt.analysis import subset as sus
from fowt.analysis.scores import COMMON_SCORES, Score
from fowt.errors import FowtInputError
from fowt.pipeline.fields import Integer, Number, Section, fail, unique_list

_SUBSET = sus.SubsetSettings()
#: The tail levels of the wind-or-waves question, and its sizes.
ATTRIBUTION_PROBABILITIES: tuple[float, ...] = (1e-4, 1e-6)
ATTRIBUTION_SAMPLES = 16
ATTRIBUTION_REALIZATIONS = 16


class TailsSettings(Section):
    """Tail probabilities of per-trial scores down to target_probability by subset simulation with pCN
    moves, runs independent runs combined, and the wind-or-waves question at the last levels
    (fowt.analysis.tails, docs/tails.md). Off by default: at the defaults a score costs about
    runs × 7,000 trials (about 10 min per score on two cores)."""

    enabled: bool = Field(False, description="Run the tails stage (results/tails.zarr, tails.csv, figures/tails.png).")
    scores: unique_list(str, min_length=1) = Field(  # type: ignore[valid-type]
        ("max_surge", "absmax_pitch"),
        description=f"Scores <sense>_<variable>, sense max | min | absmax (e.g. {', '.join(COMMON_SCORES)}).")
    target_probability: Number = Field(_SUBSET.target_probability, gt=0, lt=1,
                                       description="Stop at the level exceeded with this probability per trial.")
    stop_level: Number | None = Field(
        None, description="Or stop once a level passes this value of the score (its unit; one score only), and "
        "give the probability of exceeding it.")
    p0: Number = Field(_SUBSET.p0, gt=0, le=0.5, description="Conditional probability of each level.")
    n_per_level: Integer = Field(_SUBSET.n_per_level, ge=4, le=1_000_000,
                                 description="Samples per level N; p0 · N chains, a whole number dividing N.")
    runs: Integer = Field(4, ge=1, le=1000, description="Independent runs combined (their spread checks the stated CoV).")
    seed: Integer = Field(_SUBSET.seed, ge=0, le=2**63 - 1, description="Seed of the runs' standard-normal streams.")
    max_levels: Integer = Field(_SUBSET.max_levels, ge=1, le=100, description="At most this many levels per run.")
    initial_correlation: Number = Field(_SUBSET.initial_correlation, ge=0, lt=1,
                                        description="pCN correlation rho of the first level (then adapted).")
    attribution_probabilities: unique_list(Annotated[Number, Field(gt=0, lt=1)]) = Field(  # type: ignore[valid-type]
        ATTRIBUTION_PROBABILITIES,
        description="Tail levels (nearest to these probabilities) whose samples are re-run with one input kept.")
    attribution_samples: Integer = Field(ATTRIBUTION_SAMPLES, ge=1, le=10_000,
                                         description="Conditional samples re-run per tail level.")
    attribution_realizations: Integer = Field(ATTRIBUTION_REALIZATIONS, ge=2, le=10_000,
                                              description="R: re-runs per sample with its wind kept, and with its waves kept.")
    budget: Integer | None = Field(None, ge=1, description="Refuse to start when all runs need more trials than this.")

    @model_validator(mode="after")
    def _subset(self) -> TailsSettings:
        for index, name in enumerate(self.scores):
            try:
                Score.parse(name)
            except FowtInputError as exc:
                raise fail(("scores", index), name, str(exc).split("; ", 1)[-1]) from None
        if self.stop_level is not None and len(self.scores) > 1:
            raise fail(("stop_level",), self.stop_level, f"give it for one score only (scores has {len(self.scores)})")
        try:
            self.subset(Score.parse(self.scores[0]))
        except FowtInputError as exc:
            field, _, message = str(exc).partition(": ")
            raise fail((field,), getattr(self, field, None), message.split("; ", 1)[-1]) from None
        if self.budget is not None and self.budget < self.cost():
            raise fail(("budget",), self.budget, f"the runs need {self.cost()} trials to reach "
                       f"{self.target_probability:g}; raise the budget or lower runs or n_per_level")
        return self

    def check_run(self, run: Any) -> None:
        """The tails run on the study's own time grid, whatever it is: nothing to relate."""

    def subset(self, score: Score) -> sus.SubsetSettings:
        """The library's settings of one run of ``score`` (the stop level as a level of its exceedance g)."""
        stop = None if self.stop_level is None else score.sign * self.stop_level
        return sus.SubsetSettings(p0=self.p0, n_per_level=self.n_per_level, target_probability=self.target_probability,
                                  stop_level=stop, max_levels=self.max_levels,
                                  initial_correlation=self.initial_correlation, seed=self.seed)

    def cost(self) -> int:
        """Trials of all runs of one score to the target (the wind-or-waves re-runs not counted)."""
        return self.runs * self.subset(Score.parse(self.scores[0])).runs_needed()


class TailsStage(Section):
    """The settings file of the tails stage: the section, the simulation and the rotor table's checksum."""

    tails: TailsSettings
    simulation: dict[str, Any] = Field(description="physics, environment and run as fowt.spec writes them")
    rotor_table: str = Field(description="the rotor table's label")
    rotor_table_sha256: str = Field("", description="its content's SHA-256 (checked when it is loaded)")

    def model_parts(self) -> tuple[Any, Any, Any]:
        """``(physics, environment, run)`` decoded from :attr:`simulation`."""
        from fowt import spec

        return (spec.physics_from_dict(self.simulation["physics"]), spec.environment_from_dict(self.simulation["environment"]),
                spec.run_from_dict(self.simulation["run"]))

    def plain(self) -> dict[str, Any]:
        return self.model_dump(mode="json")


def content_label(sha256: str) -> str:
    """A rotor table's name from its content alone (the bundled table it is, else its checksum), so that
    renaming or moving the file changes nothing the tails depend on."""
    from fowt.model.rotor_sources import BUNDLED_TABLES

    return next((f"{name} (bundled)" for name, table in BUNDLED_TABLES.items() if table.sha256 == sha256),
                f"rotor table sha256 {sha256[:16]}")


def tails_stage(tails: TailsSettings, physics: Any, environment: Any, run: Any, rotor_label: str,
                rotor_sha256: str = "") -> TailsStage:
    """The stage's settings from typed library objects (the study's, or ``fowt tails``' flags)."""
    from fowt.spec import to_plain

    simulation = {"physics": to_plain(physics), "environment": to_plain(environment), "run": to_plain(run)}
    return TailsStage(tails=tails, simulation=simulation, rotor_table=rotor_label, rotor_table_sha256=rotor_sha256)


__all__ = ["TailsSettings", "TailsStage", "content_label", "tails_stage"]
