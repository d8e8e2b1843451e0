"""envs/fowt.yaml (the rules' conda environment) matches pyproject.toml's runtime dependencies."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
ENV_FILE = REPO / "envs" / "fowt.yaml"

#: PyPI name -> conda-forge / bioconda name, where they differ.
CONDA_NAMES = {"matplotlib": "matplotlib-base", "snakemake": "snakemake-minimal", "dask": "dask-core"}
#: Packages the environment needs beyond fowt's dependencies.
ENV_ONLY = {"python", "pip"}

_REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9_.\-]+)\s*(?:\[[^\]]*\])?\s*(.*?)\s*$")


def _split(requirement: str) -> tuple[str, str]:
    match = _REQUIREMENT.match(requirement.split(";")[0])
    assert match, requirement
    name, spec = match.groups()
    return name.lower().replace("_", "-"), spec.replace(" ", "")


def pyproject_dependencies() -> dict[str, str]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    return dict(_split(r) for r in project["dependencies"])


def env_dependencies() -> tuple[dict[str, str], dict]:
    env = yaml.safe_load(ENV_FILE.read_text())
    deps = {}
    for entry in env["dependencies"]:
        assert isinstance(entry, str), f"envs/fowt.yaml: unexpected entry {entry!r} (a pip section is not used)"
        name, spec = _split(entry)
        deps[name] = spec
    return deps, env


def test_env_has_every_runtime_dependency_with_the_same_bound():
    wanted = {CONDA_NAMES.get(name, name): spec for name, spec in pyproject_dependencies().items()}
    have, _ = env_dependencies()
    missing = sorted(set(wanted) - set(have))
    assert not missing, f"envs/fowt.yaml lacks {missing} (from pyproject.toml)"
    different = {name: (wanted[name], have[name]) for name in wanted if wanted[name] != have[name]}
    assert not different, f"version bounds differ (pyproject, env): {different}"


def test_env_has_nothing_else():
    wanted = {CONDA_NAMES.get(name, name) for name in pyproject_dependencies()}
    have, _ = env_dependencies()
    extra = sorted(set(have) - wanted - ENV_ONLY)
    assert not extra, f"envs/fowt.yaml has {extra}, which pyproject.toml does not list"


def test_env_python_matches_requires_python():
    requires = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["requires-python"]
    have, env = env_dependencies()
    assert have["python"] == requires.replace(" ", "")
    assert env["channels"][0] == "conda-forge"


def test_every_rule_uses_the_env():
    rules = sorted((REPO / "workflow" / "rules").glob("*.smk"))
    text = "\n".join(p.read_text() for p in rules)
    common = (REPO / "workflow" / "rules" / "common.smk").read_text()
    assert 'ENV = "../../envs/fowt.yaml"' in common
    assert (REPO / "workflow" / "rules" / "../../envs/fowt.yaml").resolve() == ENV_FILE
    n_rules = len(re.findall(r"^(?:rule|checkpoint) \w+:", text, flags=re.MULTILINE))
    assert text.count("    conda:\n        ENV") == n_rules
