"""fowt.pipeline.config: the study model (validation, typed settings), its generated JSON schema, and the hashes the pipeline's paths use."""

from __future__ import annotations

import dataclasses
import inspect
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from fowt import spec as spec_json
from fowt.errors import FowtInputError
from fowt.model.physics import Physics
from fowt.model.rotor_sources import BUNDLED_TABLES, RotorSource
from fowt.pipeline import config as cfg
from fowt.pipeline import schema as config_schema

REPO = Path(__file__).resolve().parents[2]
SCHEMA = yaml.safe_load((REPO / "src" / "fowt" / "data" / "config.schema.yaml").read_text())
DEFAULT = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


def variant(name: str) -> dict:
    return cfg.merge_config(DEFAULT, yaml.safe_load((REPO / "config" / name).read_text()))


def with_(base: dict, **changes) -> dict:
    """``base`` with dotted-key changes, e.g. ``with_(c, **{"run.spin_up_s": 9})``."""
    out = cfg.merge_config(base, {})
    for dotted, value in changes.items():
        target = out
        *parents, last = dotted.split(".")
        for part in parents:
            target[part] = dict(target.get(part) or {})
            target = target[part]
        target[last] = value
    return out


# ----------------------------------------------------------------------------------------------
# The shipped configs
# ----------------------------------------------------------------------------------------------


def test_default_config_is_the_full_study():
    study = cfg.validate_config(DEFAULT, SCHEMA, base_dir=REPO)
    assert study.n_trials == 10_000
    assert (study.run.duration_s, study.run.spin_up_s, study.run.dt_s, study.run.output_dt_s) == (2000.0, 500.0, 0.05, 0.5)
    assert study.run.n_outputs == 3001
    assert study.environment.mean_wind_mps == 20.0
    assert study.environment.turbulence_class == "B"
    assert study.physics.name == "paper" and study.physics == Physics()
    assert study.rotor.path is None and len(study.rotor.sha256) == 64
    assert study.n_trials % study.block_size == 0
    # four jobs of 2,500 trials (two per core, their start-up spread thin), stored in chunks of 250
    assert (study.block_size, study.trials_per_chunk) == (2500, 250)


@pytest.mark.parametrize("block_size, chunk_size, per_chunk", [(4, None, 4), (4, 2, 2), (4, 4, 4), (2, 250, 2)])
def test_a_chunk_is_at_most_a_block(block_size, chunk_size, per_chunk):
    study = cfg.validate_config(with_(variant("ci.yaml"), block_size=block_size, chunk_size=chunk_size), base_dir=REPO)
    assert study.trials_per_chunk == per_chunk


@pytest.mark.parametrize("name", ["quick.yaml", "ci.yaml"])
def test_variants_validate_and_are_small(name):
    study = cfg.validate_config(variant(name), SCHEMA, base_dir=REPO)
    assert study.n_trials * study.run.n_steps <= 40 * 8000


def test_the_paper_study_uses_the_bundled_aerodyn_table_by_default():
    study = cfg.validate_config(DEFAULT, SCHEMA, base_dir=REPO)
    assert DEFAULT["rotor_table"] == "aerodyn"
    assert study.rotor == RotorSource("aerodyn", None, BUNDLED_TABLES["aerodyn"].sha256)
    without = {k: v for k, v in DEFAULT.items() if k != "rotor_table"}
    assert cfg.validate_config(without, SCHEMA, base_dir=REPO).rotor == study.rotor
    rosco = cfg.validate_config(with_(DEFAULT, rotor_table="rosco"), SCHEMA, base_dir=REPO)
    assert rosco.rotor.label == "rosco (bundled Cp_Ct_Cq.NREL5MW.txt)" and rosco.rotor.license == "Apache-2.0"
    assert rosco.simulation_hash != study.simulation_hash


def test_schema_lists_every_physics_setting():
    props = SCHEMA["properties"]["physics_overrides"]["properties"]
    assert set(props) == {f.name for f in dataclasses.fields(Physics)} - {"name"}


def test_schema_and_python_agree_on_top_level_keys():
    assert set(SCHEMA["properties"]) == set(cfg.TOP_LEVEL_KEYS)
    assert set(SCHEMA["properties"]["analysis"]["properties"]) == set(cfg.ANALYSIS_KEYS)


# ----------------------------------------------------------------------------------------------
# The schema is generated from the model; defaults have one source
# ----------------------------------------------------------------------------------------------


def test_the_shipped_schema_is_the_generated_one():
    """Editing config.schema.yaml by hand, or the model without regenerating it, fails here."""
    shipped = (REPO / "src" / "fowt" / "data" / "config.schema.yaml").read_text(encoding="utf-8")
    assert shipped == config_schema.schema_yaml(), "run: python -m fowt.pipeline.schema --write"
    assert cfg.default_schema_path().read_text(encoding="utf-8") == shipped
    assert config_schema.main(["--check"]) == 0


def test_the_generated_schema_is_valid_and_accepts_the_shipped_configs():
    import jsonschema

    validator = jsonschema.validators.validator_for(SCHEMA)
    validator.check_schema(SCHEMA)
    for config in (DEFAULT, variant("quick.yaml"), variant("ci.yaml")):
        validator(SCHEMA).validate(config)
    assert not validator(SCHEMA).is_valid(with_(DEFAULT, n_trials=0))


def test_schema_command_prints_the_schema(tmp_path):
    out = subprocess.run([sys.executable, "-m", "fowt.pipeline.schema"], capture_output=True, text=True, cwd=tmp_path, check=True)
    assert out.stdout == config_schema.schema_yaml()
    stale = tmp_path / "stale.yaml"
    stale.write_text(out.stdout.replace("maximum: 1000000", "maximum: 20000", 1))
    assert config_schema.main(["--check", "--path", str(stale)]) == 1


def test_defaults_come_from_the_library():
    """The config restates no default the library has: dataclass defaults, signature defaults, kernel limits."""
    from fowt.analysis.extremes import summarize_extremes
    from fowt.analysis.heave_pitch import MODES, conditional_pdfs
    from fowt.analysis.spectra import event_spectra
    from fowt.model.kernel.lanes import MAX_COMPONENTS
    from fowt.simulate import simulate_trials

    def default(function, name):
        return inspect.signature(function).parameters[name].default

    props = SCHEMA["properties"]
    analysis = props["analysis"]["properties"]
    extremes = analysis["extremes"]["properties"]
    assert extremes["return_periods"]["default"] == list(default(summarize_extremes, "return_periods"))
    assert extremes["confidence"]["default"] == default(summarize_extremes, "confidence")
    assert extremes["seed"]["default"] == default(summarize_extremes, "seed")
    heave_pitch = analysis["heave_pitch"]["properties"]
    assert heave_pitch["pdf_mode"]["default"] == default(conditional_pdfs, "mode")
    assert heave_pitch["pdf_mode"]["enum"] == list(MODES)
    assert heave_pitch["tail"]["default"] == default(conditional_pdfs, "tail")
    assert analysis["spectra"]["properties"]["max_frequency_hz"]["default"] == default(event_spectra, "max_frequency_hz")
    assert props["wave_phases"]["default"] == default(simulate_trials, "wave_phases")
    assert cfg.MAX_COMPONENTS == MAX_COMPONENTS
    assert props["physics_overrides"]["properties"]["wave_components"]["maximum"] == MAX_COMPONENTS
    from fowt.inputs.environment import Environment

    environment = props["environment"]["properties"]
    assert {k: environment[k]["default"] for k in environment} == dataclasses.asdict(Environment())
    # overrides have no default of their own (the preset's apply)
    assert not any("default" in p for p in props["physics_overrides"]["properties"].values())
    study = cfg.validate_config(variant("ci.yaml"), base_dir=REPO)
    assert study.extremes.return_periods == tuple(float(p) for p in default(summarize_extremes, "return_periods"))
    assert study.environment == Environment() and study.physics_overrides == {}


def test_the_pdf_bins_default_is_bins():
    config = variant("ci.yaml")
    del config["analysis"]["heave_pitch"]["pdf_bins"]
    config["analysis"]["heave_pitch"]["bins"] = 7
    assert cfg.validate_config(config, base_dir=REPO).heave_pitch.pdf_bins == 7


# ----------------------------------------------------------------------------------------------
# Blocks and hashes
# ----------------------------------------------------------------------------------------------


def test_block_ranges_are_deterministic_by_index():
    assert cfg.block_ranges(5, 2) == [(0, 2), (2, 4), (4, 5)]
    assert cfg.block_ranges(6, 2)[:2] == cfg.block_ranges(5, 2)[:2]
    assert cfg.block_ranges(10_000, 250)[-1] == (9750, 10_000)
    assert cfg.block_ranges(3, 10) == [(0, 3)]


def test_simulation_hash_ignores_trial_count_block_size_threads_and_analysis():
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    for change in (
        {"n_trials": 40},
        {"block_size": 3},
        {"threads": 2},
        {"analysis.bands.percentiles": [5, 95]},
        {"analysis.distributions.bins": 7},
        {"analysis.kd_sweep.kd_count": 5},
        {"analysis.steady.window_s": 10.0},
    ):
        other = cfg.validate_config(with_(variant("ci.yaml"), **change), SCHEMA, base_dir=REPO)
        assert other.simulation_hash == base.simulation_hash, change


@pytest.mark.parametrize(
    "change",
    [
        {"physics_overrides.derivative_gain": 0.2},
        {"physics_overrides.nearest_lookup": False},
        {"preset": "corrected"},
        {"environment.mean_wind_mps": 18.0},
        {"environment.turbulence_class": "A"},
        {"run.duration_s": 80.0},
        {"run.dt_s": 0.025},
        {"seed_root": 7},
        {"wave_phases": "numpy-legacy"},
    ],
)
def test_simulation_hash_changes_with_what_changes_a_trajectory(change):
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    other = cfg.validate_config(with_(variant("ci.yaml"), **change), SCHEMA, base_dir=REPO)
    assert other.simulation_hash != base.simulation_hash


def test_simulation_hash_uses_resolved_physics_and_int_float_spelling_does_not_matter():
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    same = with_(variant("ci.yaml"), **{"physics_overrides.double_drag": True, "run.duration_s": 60, "environment.mean_wind_mps": 20})
    assert cfg.validate_config(same, SCHEMA, base_dir=REPO).simulation_hash == base.simulation_hash


def test_rotor_table_is_hashed_by_content_not_path(tmp_path):
    bundled = RotorSource.resolve("aerodyn").file()
    copy = tmp_path / "table.nc"
    copy.write_bytes(bundled.read_bytes())
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    moved = cfg.validate_config(with_(variant("ci.yaml"), rotor_table=str(copy)), SCHEMA, base_dir=REPO)
    assert moved.simulation_hash == base.simulation_hash
    copy.write_bytes(bundled.read_bytes() + b"\n# changed\n")
    changed = cfg.validate_config(with_(variant("ci.yaml"), rotor_table=str(copy)), SCHEMA, base_dir=REPO)
    assert changed.simulation_hash != base.simulation_hash


def test_steady_spec_ignores_environment_and_kd_spec_ignores_run_length():
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    windier = cfg.validate_config(with_(variant("ci.yaml"), **{"environment.mean_wind_mps": 15.0}), SCHEMA, base_dir=REPO)
    assert windier.steady_spec() == base.steady_spec()
    assert windier.kd_sweep_spec() != base.kd_sweep_spec()
    longer = cfg.validate_config(with_(variant("ci.yaml"), **{"run.duration_s": 80.0}), SCHEMA, base_dir=REPO)
    assert longer.kd_sweep_spec() == base.kd_sweep_spec()


def test_physics_round_trips_through_json():
    study = cfg.validate_config(with_(variant("ci.yaml"), **{"physics_overrides.fixed_blade_pitch_rad": 0.3}), SCHEMA)
    assert spec_json.physics_from_dict(spec_json.to_plain(study.physics)) == study.physics
    assert spec_json.environment_from_dict(spec_json.to_plain(study.environment)) == study.environment
    assert spec_json.run_from_dict(spec_json.to_plain(study.run)) == study.run


def test_config_hash_is_canonical():
    assert cfg.config_hash({"a": 1, "b": [1, 2]}) == cfg.config_hash({"b": (1, 2), "a": 1})
    assert len(cfg.config_hash({})) == cfg.HASH_LENGTH


# ----------------------------------------------------------------------------------------------
# Bad input: one line naming the field and what is allowed, with and without the schema layer
# ----------------------------------------------------------------------------------------------

BAD = [
    ({"bogus": 1}, "unknown key 'bogus'"),
    ({"n_trials": -5}, "n_trials: -5 is not allowed; use an integer from 1 to 1000000"),
    ({"n_trials": 0}, "n_trials: 0"),
    ({"n_trials": "many"}, "n_trials: 'many'"),
    ({"n_trials": True}, "n_trials: true"),
    ({"chunk_size": 3, "block_size": 4}, "chunk_size: 3 is not allowed; use a divisor of block_size (4), or null"),
    ({"chunk_size": 0}, "chunk_size: 0 is not allowed"),
    ({"block_size": 2.5}, "block_size: 2.5"),
    ({"seed_root": -1}, "seed_root: -1"),
    ({"preset": "betti"}, "preset: 'betti'"),
    ({"wave_phases": "legacy"}, "wave_phases: 'legacy'"),
    ({"physics_overrides.double_drag": "yes"}, "physics_overrides.double_drag: 'yes'"),
    ({"physics_overrides.not_a_switch": True}, "unknown key 'not_a_switch'"),
    ({"physics_overrides.wave_components": 1}, "wave_components"),
    ({"physics_overrides.wave_components": 5000}, "physics_overrides.wave_components: 5000 is not allowed; use an integer from 2 to 1024"),
    ({"physics_overrides.initial_state": [1, 2]}, "physics_overrides.initial_state: [1, 2] is not allowed; use a list of 7 values"),
    ({"physics_overrides.wave_band_low_fpm": 6.0}, "physics_overrides: wave_band_low_fpm/wave_band_high_fpm: 6.0/5.0 must satisfy"),
    ({"environment.mean_wind_mps": 0}, "environment.mean_wind_mps: 0"),
    ({"environment.turbulence_class": "D"}, "environment.turbulence_class: 'D'"),
    ({"environment.wind_model": "kaimal"}, "environment.wind_model: 'kaimal'"),
    ({"environment.gusts": 1}, "unknown key 'gusts'"),
    ({"run.spin_up_s": 60.0}, "run.spin_up_s: 60.0 is not allowed; it must be shorter than run.duration_s"),
    ({"run.spin_up_s": 500.0}, "run.spin_up_s: 500.0"),
    ({"run.dt_s": 0.03}, "a whole number of steps of run.dt_s"),
    ({"run.dt_s": -0.05}, "run.dt_s: -0.05"),
    ({"run.output_dt_s": 0.01}, "run.output_dt_s"),
    ({"run.output_dt_s": 0.75}, "run.output_dt_s: 0.75 is not allowed; the kept time run.duration_s - run.spin_up_s (50 s) must be"),
    ({"environment": None}, "environment: null is not allowed; use a mapping with keys"),
    ({"threads": 0}, "threads: 0"),
    ({"time_chunk": 0}, "time_chunk: 0 is not allowed; use an integer from 1 to 4000000"),
    ({"time_chunk": "256"}, "time_chunk: '256'"),
    ({"analysis.bands.percentiles": [10, 150]}, "analysis.bands.percentiles[1]: 150"),
    ({"analysis.bands.percentiles": []}, "analysis.bands.percentiles"),
    ({"analysis.bands.percentiles": [50, 50]}, "analysis.bands.percentiles"),
    ({"analysis.bands.percentiles": "50"}, "analysis.bands.percentiles: '50'"),
    ({"analysis.distributions.bins": 0}, "analysis.distributions.bins: 0"),
    ({"analysis.distributions.stride": 1000}, "analysis.distributions.stride: 1000"),
    ({"analysis.steady.window_s": 100.0}, "analysis.steady.window_s: 100.0"),
    ({"analysis.kd_sweep.kd_max": 0.05}, "analysis.kd_sweep.kd_max: 0.05"),
    ({"analysis.kd_sweep.kd_count": 0}, "analysis.kd_sweep.kd_count: 0"),
    ({"analysis.kd_sweep.duration_s": 20.01}, "analysis.kd_sweep.duration_s: 20.01 is not allowed; it must be a whole number of steps of run.dt_s"),
    ({"analysis.steady.duration_s": 60.25}, "analysis.steady.duration_s: 60.25 is not allowed; it must be a whole number of steps of run.output_dt_s"),
    ({"analysis.other": {}}, "unknown key 'other'"),
    ({"rotor_table": "no/such/table.nc"}, "rotor_table: 'no/such/table.nc'"),
    ({"rotor_table": "table.csv"}, "rotor_table: 'table.csv'"),
    ({"rotor_table": None}, "rotor_table: null"),
    ({"rotor_table": "bundled"}, "rotor_table: 'bundled' is not allowed; use 'aerodyn' or 'rosco'"),
]


@pytest.mark.parametrize("change, expected", BAD, ids=[next(iter(c)) + "=" + repr(next(iter(c.values()))) for c, _ in BAD])
def test_bad_values_give_one_line_naming_the_field(change, expected):
    with pytest.raises(FowtInputError) as info:
        cfg.validate_config(with_(variant("ci.yaml"), **change), base_dir=REPO)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("config: ")
    assert expected in message
    assert "allowed" in message or "must" in message


def test_the_schema_argument_is_accepted_and_changes_nothing():
    change = {"analysis.bands.percentiles": [10, 150]}
    messages = set()
    for schema in (SCHEMA, None, {}):
        with pytest.raises(FowtInputError) as info:
            cfg.validate_config(with_(variant("ci.yaml"), **change), schema, base_dir=REPO)
        messages.add(str(info.value))
    assert messages == {"config: analysis.bands.percentiles[1]: 150 is not allowed; use a number from 0 to 100"}
    assert cfg.validate_config(DEFAULT, SCHEMA, base_dir=REPO).study_hash == cfg.validate_config(DEFAULT, base_dir=REPO).study_hash


def test_missing_keys_are_named():
    broken = variant("ci.yaml")
    del broken["run"]["dt_s"]
    with pytest.raises(FowtInputError, match=r"^config: missing key 'dt_s' in run; give a number from 0.0001 to 0.5$"):
        cfg.validate_config(broken)


def test_not_a_mapping():
    with pytest.raises(FowtInputError, match="mapping"):
        cfg.validate_config(["n_trials", 4], SCHEMA)


def test_describe_covers_the_schema_shapes():
    assert cfg.describe({"type": "integer", "minimum": 1, "maximum": 9}) == "an integer from 1 to 9"
    assert cfg.describe({"type": "number", "exclusiveMinimum": 0}) == "a number > 0"
    assert cfg.describe({"enum": ["a", "b"]}) == "one of 'a', 'b'"
    assert cfg.describe({"type": ["number", "null"], "exclusiveMinimum": 0}) == "a number > 0 or null"
    assert cfg.describe({"type": "array", "items": {"type": "number"}, "minItems": 1}) == "a non-empty list of values, each a number"
    assert cfg.describe({"anyOf": [{"type": "number", "exclusiveMinimum": 0}, {"type": "null"}]}) == "a number > 0 or null"


# ----------------------------------------------------------------------------------------------
# fowt check-config (the same validation from the command line)
# ----------------------------------------------------------------------------------------------


def _stages(*args):
    return subprocess.run([sys.executable, "-m", "fowt.pipeline.stages", *args], capture_output=True, text=True, cwd=REPO, check=False)


def test_check_config_command():
    ok = _stages("check-config", "--configfile", str(REPO / "config" / "ci.yaml"), "--config", "n_trials=5")
    assert ok.returncode == 0, ok.stderr
    assert "5 trials in 3 blocks of 2" in ok.stdout
    bad = _stages("check-config", "--config", "run={spin_up_s: 3000}")
    assert bad.returncode == 2
    assert bad.stderr.strip().count("\n") == 0
    assert bad.stderr.startswith("fowt: error: config: run.spin_up_s: 3000")


def test_the_physics_integrated_is_resolved_against_the_rotor_table_before_hashing():
    """On the coarse ROSCO table the paper's nearest lookup is not integrated: the hash, the spec and
    the provenance say what is, the requested value stands beside it, and toggling it changes nothing."""
    rosco = with_(DEFAULT, rotor_table="rosco")
    asked = cfg.validate_config(rosco)
    bilinear = cfg.validate_config(with_(rosco, **{"physics_overrides.nearest_lookup": False}))
    assert asked.physics_requested.nearest_lookup and not asked.physics.nearest_lookup
    assert asked.simulation_hash == bilinear.simulation_hash
    assert asked.simulation_spec()["physics"]["nearest_lookup"] is False
    assert asked.physics_adjustments() == {"nearest_lookup": True} and bilinear.physics_adjustments() == {}
    assert asked.study_spec()["physics_requested"] == {"nearest_lookup": True}
    assert "physics_requested" not in bilinear.study_spec()
    (warning,) = asked.warnings()
    assert warning.startswith("physics: nearest_lookup: True is not what is integrated with rotor table rosco")
    assert not bilinear.warnings()
    # on the authors' fine table the switch is integrated as asked, and so it is hashed
    fine = cfg.validate_config(DEFAULT)
    assert fine.physics.nearest_lookup and fine.physics == fine.physics_requested and not fine.warnings()
    nearest_off = cfg.validate_config(with_(DEFAULT, **{"physics_overrides.nearest_lookup": False}))
    assert nearest_off.simulation_hash != fine.simulation_hash


def test_unset_sea_state_leaves_the_environment_and_its_hash_as_before():
    """The sea-state fields are left out of the hashed settings while null: existing studies keep their hashes."""
    study = cfg.validate_config(DEFAULT, SCHEMA, base_dir=REPO)
    assert spec_json.to_plain(study.environment) == {
        "mean_wind_mps": 20.0, "wind_model": "IECVKM", "turbulence_class": "B", "hub_height_m": 90.0,
        "wave_reference_wind_mps": None,
    }


def test_a_sea_state_is_configured_hashed_and_round_trips():
    base = cfg.validate_config(variant("ci.yaml"), SCHEMA, base_dir=REPO)
    sea = {"environment.significant_wave_height_m": 6.0, "environment.peak_period_s": 11.0,
           "environment.peak_enhancement": 3.3}
    study = cfg.validate_config(with_(variant("ci.yaml"), **sea), SCHEMA, base_dir=REPO)
    assert study.simulation_hash != base.simulation_hash
    assert study.simulation_spec()["environment"]["peak_period_s"] == 11.0
    assert spec_json.environment_from_dict(spec_json.to_plain(study.environment)) == study.environment
    steeper = cfg.validate_config(with_(variant("ci.yaml"), **{**sea, "environment.peak_enhancement": 5.0}),
                                  SCHEMA, base_dir=REPO)
    assert steeper.simulation_hash != study.simulation_hash


@pytest.mark.parametrize(
    "changes, needle",
    [
        ({"environment.significant_wave_height_m": 6.0}, "peak_period_s"),
        ({"environment.significant_wave_height_m": 6.0, "environment.peak_period_s": 11.0,
          "environment.peak_enhancement": 9.0}, "peak_enhancement"),
        ({"environment.significant_wave_height_m": -1.0, "environment.peak_period_s": 11.0},
         "significant_wave_height_m"),
        ({"environment.significant_wave_height_m": 6.0, "environment.peak_period_s": 11.0,
          "environment.wave_reference_wind_mps": 20.0}, "wave_reference_wind_mps"),
    ],
)
def test_bad_sea_states_are_one_line_config_errors(changes, needle):
    with pytest.raises(FowtInputError, match=needle) as error:
        cfg.validate_config(with_(variant("ci.yaml"), **changes), SCHEMA, base_dir=REPO)
    assert "\n" not in str(error.value)


# ----------------------------------------------------------------------------------------------
# Config errors before any job, the same in fowt check-config, ./dev study and snakemake
# ----------------------------------------------------------------------------------------------

PREFLIGHT = "import sys; from fowt.pipeline.stages.check_config import preflight; sys.exit(preflight(sys.argv[1:]))"
BAD_CONFIG_ARGUMENTS = {
    "missing": (["--configfile", "{tmp}/missing.yaml"], "cannot read"),
    "binary": (["--configfile", "{tmp}/binary.yaml"], "is not a text file"),
    "empty": (["--configfile", "{tmp}/empty.yaml"], "is empty"),
    "dotted": (["--config", "run.dt_s=0.1"], "--config 'run={dt_s: 0.1}'"),
    "no value": (["--config", "n_trials"], "use KEY=VALUE"),
    "unreadable rotor table": (["--config", "rotor_table={tmp}/table.txt"], "rotor_table:"),
    "nested value": (["--config", "physics_overrides={nearest_lookup: maybe}"], "physics_overrides.nearest_lookup"),
}


def _bad_files(tmp_path):
    (tmp_path / "binary.yaml").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "empty.yaml").write_text("")
    (tmp_path / "table.txt").write_bytes(b"\xff\xfe" + bytes(range(256)) * 8)


@pytest.mark.parametrize("case", sorted(BAD_CONFIG_ARGUMENTS))
def test_check_config_and_the_preflight_refuse_bad_arguments_in_one_line(tmp_path, case):
    _bad_files(tmp_path)
    args, needle = BAD_CONFIG_ARGUMENTS[case]
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    checked = _stages("check-config", *args)
    assert checked.returncode == 2 and checked.stderr.count("\n") == 1 and needle in checked.stderr, checked.stderr
    if case not in ("unreadable rotor table", "nested value"):  # those reach the Snakefile's validation
        before = subprocess.run([sys.executable, "-c", PREFLIGHT, *args],
                                capture_output=True, text=True, cwd=REPO, check=False)
        assert before.returncode == 2 and before.stderr == checked.stderr


def test_nested_command_line_values_reach_the_snakefile_as_in_a_config_file():
    from fowt.pipeline.stages.check_config import command_line_values

    assert command_line_values({"nearest_lookup": "false", "wave_components": "200", "fixed_blade_pitch_rad": "null"}) == {
        "nearest_lookup": False, "wave_components": 200, "fixed_blade_pitch_rad": None}
    assert command_line_values("rosco") == "rosco"


@pytest.mark.parametrize("case", ["unreadable rotor table", "nested value"])
def test_snakemake_gives_check_configs_verdict_before_any_job(tmp_path, case):
    _bad_files(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in BAD_CONFIG_ARGUMENTS[case][0]]
    dry = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-s", str(REPO / "Snakefile"), "--directory",
                          str(tmp_path / "work"), *args], capture_output=True, text=True, check=False)
    checked = _stages("check-config", *args)
    assert dry.returncode == 2 and dry.stderr.strip().splitlines()[-1] == checked.stderr.strip()
    assert not (tmp_path / "work" / "results").exists()


# ----------------------------------------------------------------------------------------------
# YAML fowt reads: a key given twice, an anchor inside itself (fast: in-process)
# ----------------------------------------------------------------------------------------------

TWICE = "n_trials: 40\nseed_root: 7\nn_trials: 80\n"
NESTED_TWICE = "environment:\n  mean_wind_mps: 12\n  turbulence_class: A\n  mean_wind_mps: 14\n"
RECURSIVE = "n_trials: 40\nphysics_overrides: &loop\n  again: *loop\n"
ALIAS_BOMB = "".join(
    f"{name}: &{name} [{', '.join([f'*{previous}'] * 10) if previous else ', '.join(['1'] * 10)}]\n"
    for previous, name in zip(["", "a", "b", "c", "d", "e"], "abcdef")
)


def _check_config_error(path) -> str:
    from fowt.pipeline.stages.check_config import check_config

    with pytest.raises(FowtInputError) as error:
        check_config(configfile=[str(path)])
    message = str(error.value)
    assert "\n" not in message and str(path) in message, message
    return message


@pytest.mark.parametrize(
    "text, needles",
    [
        (TWICE, ("line 3", "key 'n_trials' appears twice", "first on line 1")),
        (NESTED_TWICE, ("line 4", "key 'mean_wind_mps' appears twice", "first on line 2")),
        (RECURSIVE, ("line 3", "alias *loop", "anchor &loop (line 2)", "recursive anchors are not allowed")),
        (ALIAS_BOMB, ("line 5", "expand to more than 100000 values")),
    ],
    ids=["key-twice", "nested-key-twice", "recursive-anchor", "alias-bomb"],
)
def test_a_hostile_config_file_is_refused_in_one_line_naming_the_line(tmp_path, text, needles):
    path = tmp_path / "hostile.yaml"
    path.write_text(text)
    message = _check_config_error(path)
    assert all(needle in message for needle in needles), message


def test_a_merged_key_may_still_be_overridden(tmp_path, capsys):
    from fowt.pipeline.stages.check_config import check_config, load_yaml

    path = tmp_path / "merged.yaml"
    path.write_text("environment:\n  <<: {mean_wind_mps: 12, turbulence_class: A}\n  mean_wind_mps: 14\n")
    assert load_yaml(path) == {"environment": {"mean_wind_mps": 14, "turbulence_class": "A"}}
    check_config(configfile=[str(path)])
    assert "config ok" in capsys.readouterr().out


def test_the_preflight_of_dev_study_refuses_a_key_given_twice(tmp_path, capsys):
    from fowt.pipeline.stages.check_config import preflight

    path = tmp_path / "twice.yaml"
    path.write_text(TWICE)
    assert preflight(["-c2", "--configfile", str(path)]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "twice.yaml line 3" in error and "appears twice" in error, error
    assert preflight(["-c2"]) == 0


def test_the_preflight_reads_the_snakefiles_default_config_as_strictly(tmp_path, monkeypatch, capsys):
    """./dev study checks config/config.yaml (the Snakefile's default, fowt/data/config.yaml) before Snakemake."""
    from fowt.pipeline.stages import check_config as stage

    package = tmp_path / "fowt"
    (package / "data").mkdir(parents=True)
    (package / "data" / "config.yaml").write_text((REPO / "config" / "config.yaml").read_text() + TWICE)
    monkeypatch.setattr(stage.resources, "files", lambda name: package)
    assert stage.preflight(["-c2"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "config.yaml line" in error and "key 'n_trials' appears twice" in error, error


def test_a_sea_steeper_than_any_wave_is_a_config_error_naming_its_keys():
    sea = {"environment.significant_wave_height_m": 30.0, "environment.peak_period_s": 3.0}
    with pytest.raises(FowtInputError) as error:
        cfg.validate_config(with_(variant("ci.yaml"), **sea), SCHEMA, base_dir=REPO)
    message = str(error.value)
    assert message.startswith("config: environment.significant_wave_height_m: 30 m at peak_period_s 3 s"), message
    assert "breaking limit 1/7" in message and "\n" not in message


# ----------------------------------------------------------------------------------------------
# The results folder: a study starts only in one holding nothing but fowt's own files
# ----------------------------------------------------------------------------------------------

#: A value for each kind of path field (as tests/pipeline/test_products.py fills the templates).
FIELDS = {"simulation_hash": "0123456789abcdef", "ensemble_key": "fedcba9876543210", "sha256": "33c6c91eefbf0941" * 4,
          "suffix": ".nc", "start": 250, "stop": 500, "event": "quiet_pitch_trial42_512.5-1000s", "family": "original"}


def fowt_results(folder: Path, scope_names: tuple[str, ...]) -> None:
    """Every product of the registry's scopes ``scope_names`` under ``folder``, as fowt writes them: stores
    with their writer attribute, folder products with files and the folder marker, Snakemake's stamp."""
    from fowt import store
    from fowt.pipeline import products

    for product in products.PRODUCTS:
        if product.scope not in scope_names:
            continue
        path = folder / products.path(product.name, **{name: FIELDS[name] for name in product.fields})
        if product.kind == products.ZARR:
            (path / "surge" / "c").mkdir(parents=True)
            (path / "zarr.json").write_text(json.dumps({"attributes": {store.WRITER_ATTR: store.WRITER}}))
            (path / "surge" / "c" / "0").write_bytes(b"chunk")
        elif product.kind == products.FOLDER:
            (path / "sub").mkdir(parents=True)
            for name in (store.FOLDER_MARKER, ".snakemake_timestamp", "surge_max.png", "catalog.json", "sub/item.json"):
                (path / name).write_text("x")
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text("x")


def _stages_in(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", PREFLIGHT, *args], capture_output=True, text=True, cwd=workdir,
                          check=False)


def test_a_study_is_not_started_in_a_results_folder_holding_files_fowt_did_not_write(tmp_path):
    """The user's own folder called results/: ./dev study's preflight and the Snakefile refuse in one line,
    naming five of the files and the override, and leave every file as it was; the override starts it."""
    results = tmp_path / "results"
    (results / "raw").mkdir(parents=True)
    for i in range(7):
        (results / "raw" / f"site{i}.csv").write_text("mine")
    (results / "notes.txt").write_text("mine")
    (results / "seeds.csv").write_text("mine")  # a product's name: not what tells the folder is fowt's
    before = {str(p): p.read_text() for p in results.rglob("*") if p.is_file()}

    refused = _stages_in(tmp_path, "-c2")
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1, refused.stderr
    line = refused.stderr
    assert line.startswith("fowt: error: results/ holds files fowt did not write (results/notes.txt, "
                           "results/raw/site0.csv, results/raw/site1.csv, results/raw/site2.csv, "
                           "results/raw/site3.csv and more)"), line
    assert "--config allow_foreign_results=true" in line
    from fowt.pipeline.stages.check_config import preflight

    assert preflight(["-c2", "--directory", str(tmp_path)]) == 2  # ./dev study --directory DIR looks there

    dry = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-c2", "-s", str(REPO / "Snakefile"),
                          "--configfile", str(REPO / "config" / "ci.yaml")],
                         capture_output=True, text=True, cwd=tmp_path, check=False)
    assert dry.returncode == 2 and dry.stderr.strip().splitlines()[-1] == line.strip(), dry.stderr[-2000:]
    assert {str(p): p.read_text() for p in results.rglob("*") if p.is_file()} == before
    assert not (tmp_path / "logs").exists()

    allowed = tmp_path / "allow.yaml"
    allowed.write_text("allow_foreign_results: true\n")
    assert _stages_in(tmp_path, "-c2", "--config", "allow_foreign_results=true").returncode == 0
    assert _stages_in(tmp_path, "-c2", "--configfile", str(allowed)).returncode == 0
    study = cfg.validate_config(cfg.merge_config(DEFAULT, {"allow_foreign_results": True}), SCHEMA)
    assert study.allow_foreign_results and study.study_hash == cfg.validate_config(DEFAULT, SCHEMA).study_hash


@pytest.mark.parametrize("layout", ["one study", "several studies"])
def test_a_results_folder_of_fowt_s_own_files_is_not_refused(tmp_path, layout):
    """Everything the pipeline writes (the registry's products, files in its folders, markers, Snakemake's
    stamps, writers' temporaries, the report), in one study's results/ or beside several studies' folders."""
    from fowt.pipeline import products
    from fowt.pipeline.stages.check_config import check_results_folder, foreign_results

    results = tmp_path / "results"
    studies = [results] if layout == "one study" else [results / "paper", results / "corrected"]
    for folder in studies:
        fowt_results(folder, (products.STUDY, products.INPUT, products.BLOCK, products.EVENT))
        block = folder / "blocks" / FIELDS["simulation_hash"]
        (block / "trials-0000500-0000750.zarr.tmp-999999999" / "surge").mkdir(parents=True)  # a killed writer's
        (folder / "figures" / ".bands.tmp-4242.png").write_text("x")
        (folder / "figures" / ".steady.png.k2j3h4.tmp").write_text("x")
        (folder / "events" / "new_event").mkdir()  # an empty folder Snakemake made
    if layout == "several studies":
        fowt_results(results, (products.COMPARISON,))
    (results / "report.html").write_text("<html></html>")
    (results / "old-product.zarr").mkdir()  # a store fowt wrote under a name the registry no longer has
    (results / "old-product.zarr" / "zarr.json").write_text(json.dumps({"attributes": {"fowt_version": "0.1"}}))
    assert foreign_results(results) == []
    check_results_folder(results)
    assert _stages_in(tmp_path, "-c2").returncode == 0

    (studies[-1] / "figures" / "my-plot.png").write_text("mine")
    expected = f"{studies[-1].relative_to(results)}/figures/my-plot.png".removeprefix("./")
    assert foreign_results(results) == [expected]


@pytest.mark.slow
def test_a_study_re_runs_in_the_results_of_its_last_run_but_not_beside_a_users_file(tmp_path_factory, tmp_path):
    """The ci.yaml study's own results/ (and the report of it) is never refused; one file of the user's is."""
    from collections import Counter

    from test_pipeline import base_run, copy_workdir, planned_jobs, snakemake

    from fowt.pipeline.stages.check_config import foreign_results, preflight

    work = copy_workdir(base_run(tmp_path_factory), tmp_path / "work")
    (work / "results" / "report.html").write_text("<html></html>")  # what `snakemake --report results/report.html` adds
    assert foreign_results(work / "results") == []
    assert preflight(["-c2", "--directory", str(work)]) == 0
    assert planned_jobs(work) == Counter()

    (work / "results" / "figures" / "my-sketch.png").write_text("mine")
    refused = snakemake(work, "--cores", "2", check=False)
    assert refused.returncode == 2 and "results/figures/my-sketch.png" in refused.stderr.strip().splitlines()[-1]
    assert (work / "results" / "figures" / "my-sketch.png").read_text() == "mine"
    assert planned_jobs(work, "--config", "allow_foreign_results=true") == Counter()
