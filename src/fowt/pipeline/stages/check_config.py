"""``fowt check-config``: validate a study config as the Snakefile does, without Snakemake."""

from __future__ import annotations

import functools
import json
import os
import sys
from collections.abc import Sequence
from importlib import resources
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import PROG


#: The largest YAML file fowt reads: the full study's config is about 11 kB, its schema 35 kB.
MAX_YAML_BYTES = 1 << 20
#: The most nodes a YAML document may stand for once its aliases are followed (each alias counts
#: as a copy of its anchor's nodes, as the validation sees it).
MAX_YAML_NODES = 100_000


@functools.cache
def strict_loader() -> type:
    """``yaml.SafeLoader`` refusing what a config file must not hold, each as a marked error naming the line.

    - a key given twice in one mapping (YAML says keys are unique; PyYAML keeps the last silently);
      a key from a merge (``<<: *base``) may be overridden;
    - an alias inside its own anchor (``a: &x {b: *x}``), a document that contains itself;
    - aliases that expand to more than :data:`MAX_YAML_NODES` nodes (each alias nested in others
      multiplies: a few lines can stand for billions of values).
    """
    import yaml
    from yaml.nodes import MappingNode, SequenceNode

    merge_tag = "tag:yaml.org,2002:merge"

    class RefusedYAMLError(yaml.MarkedYAMLError):
        """Valid YAML that a config file must not hold (what the message says is the whole reason)."""

        def __init__(self, problem: str, mark) -> None:
            super().__init__(problem=problem, problem_mark=mark)

    class StrictSafeLoader(yaml.SafeLoader):
        refused = RefusedYAMLError

        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                node = self.anchors.get(event.anchor)
                if node is not None and node.end_mark is None:  # its anchor's node is still being composed
                    raise RefusedYAMLError(
                        f"alias *{event.anchor} lies inside its own anchor &{event.anchor} (line "
                        f"{node.start_mark.line + 1}), so the document would contain itself; recursive anchors "
                        "are not allowed",
                        event.start_mark,
                    )
            return super().compose_node(parent, index)

        def compose_document(self):
            node = super().compose_document()
            _check_expansion(node)
            return node

        def construct_mapping(self, node, deep=False):
            if isinstance(node, MappingNode):
                first_line: dict[Any, int] = {}
                for key_node, _ in node.value:
                    if key_node.tag == merge_tag:
                        continue
                    key = self.construct_object(key_node, deep=True)
                    try:
                        seen = key in first_line
                    except TypeError:  # an unhashable key: the base class names it
                        continue
                    if seen:
                        raise RefusedYAMLError(
                            f"key {key!r} appears twice in one mapping (first on line {first_line[key] + 1}); "
                            "each key may appear once",
                            key_node.start_mark,
                        )
                    first_line[key] = key_node.start_mark.line
            return super().construct_mapping(node, deep=deep)

    def _check_expansion(root) -> None:
        """Nodes the document stands for, each alias counted as a copy; post-order without recursion."""
        sizes: dict[int, int] = {}
        stack = [(root, False)]
        while stack:
            node, children_done = stack.pop()
            if id(node) in sizes:
                continue
            if isinstance(node, SequenceNode):
                children = node.value
            elif isinstance(node, MappingNode):
                children = [item for pair in node.value for item in pair]
            else:
                sizes[id(node)] = 1
                continue
            if not children_done:
                stack.append((node, True))
                stack.extend((child, False) for child in children if id(child) not in sizes)
                continue
            sizes[id(node)] = 1 + sum(sizes[id(child)] for child in children)
            if sizes[id(node)] > MAX_YAML_NODES:
                raise RefusedYAMLError(
                    f"its aliases expand to more than {MAX_YAML_NODES} values here; a config holds far fewer",
                    node.start_mark,
                )

    return StrictSafeLoader


def load_yaml(path: str | os.PathLike, *, empty: Any = None) -> Any:
    """The YAML document in ``path``; an empty file is ``empty``, or refused as Snakemake refuses it.

    Read with :func:`strict_loader`, after its size is checked against :data:`MAX_YAML_BYTES`; every
    refusal is one line naming the file (and the line, where there is one).
    """
    import yaml

    try:
        size = os.stat(path).st_size
        if size > MAX_YAML_BYTES:
            raise FowtInputError(
                f"config: {path} has {size} bytes; at most {MAX_YAML_BYTES} are allowed in a YAML file fowt reads"
            )
        with open(path, encoding="utf-8") as handle:
            document = yaml.load(handle, Loader=strict_loader())  # noqa: S506 (a SafeLoader)
    except OSError as exc:
        raise FowtInputError(f"config: cannot read {path} ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise FowtInputError(f"config: {path} is not a text file; a config file is YAML (UTF-8)") from None
    except RecursionError:
        raise FowtInputError(f"config: {path} nests its mappings and lists too deeply to be a config") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        if isinstance(exc, strict_loader().refused):
            raise FowtInputError(f"config: {path}{where}: {problem}") from None  # the strict loader's refusals
        raise FowtInputError(f"config: {path}{where} is not valid YAML ({problem})") from None
    if document is None:
        if empty is not None:
            return empty
        raise FowtInputError(f"config: {path} is empty; a config file must be a mapping of keys (as Snakemake requires)")
    return document


def command_line_values(value: Any) -> Any:
    """A ``--config`` value as YAML would give it: Snakemake parses nested values with YAML's base
    loader, so ``physics_overrides='{nearest_lookup: false}'`` arrives as ``{'nearest_lookup': 'false'}``;
    each string inside a mapping or list is resolved again (``false``, ``0.1``, ``null``)."""
    if isinstance(value, dict):
        return {key: _resolve_scalar(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_resolve_scalar(item) for item in value]
    return value


def _resolve_scalar(value: Any) -> Any:
    import yaml

    if isinstance(value, str):
        try:
            return yaml.safe_load(value) if value.strip() else value
        except yaml.YAMLError:
            return value
    return command_line_values(value)


def preflight(argv: Sequence[str]) -> int:
    """Check the config arguments of a Snakemake command line before Snakemake parses them, with the
    same verdicts in one line: the default config and every ``--configfile`` a YAML mapping that
    :func:`load_yaml` reads (no key twice, no recursive anchor), every ``--config`` entry
    ``KEY=VALUE`` with a top-level key. Returns the exit status (0: let Snakemake run)."""
    import argparse

    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--configfile", "--configfiles", nargs="+", action="extend", default=[])
    parser.add_argument("--config", "-C", nargs="+", action="extend", default=[])
    known, _ = parser.parse_known_args(list(argv))
    try:
        # The Snakefile's default config first (fowt.pipeline.config.default_config_path(), without
        # importing the study model): a key given twice there is refused before Snakemake starts.
        load_yaml(str(resources.files("fowt").joinpath("data", "config.yaml")))
        for path in known.configfile:
            if not isinstance(load_yaml(path), dict):
                raise FowtInputError(f"config: {path} is not a mapping of keys; a config file must be one")
        for item in known.config:
            config_entry(item)
    except FowtInputError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


def config_entry(item: str) -> tuple[str, str]:
    """``KEY=VALUE`` of a ``--config`` entry as Snakemake takes it (a top-level key), or a one-line error."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise FowtInputError(f"--config: {item!r} is not allowed; use KEY=VALUE, e.g. n_trials=40")
    if "." in key:
        head, *inner = key.split(".")
        nested = text
        for name in reversed(inner):
            nested = f"{{{name}: {nested}}}"
        raise FowtInputError(
            f"--config: {item!r} is not allowed; Snakemake takes top-level keys only, so give nested "
            f"values as YAML: --config '{head}={nested}'"
        )
    return key, text


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs, values parsed as YAML (nested values as YAML mappings), like Snakemake's ``--config``."""
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        key, text = config_entry(item)
        try:
            out[key] = yaml.safe_load(text) if text else None
        except yaml.YAMLError:
            out[key] = text
    return out


def load_study_config(configfiles: Sequence[str | os.PathLike], overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The merged config dict: each ``configfile`` in turn, then the ``KEY=VALUE`` overrides."""
    from fowt.pipeline.config import merge_config

    merged: dict[str, Any] = {}
    for path in configfiles:
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise FowtInputError(f"config: {path} holds {type(data).__name__}; a config file must be a mapping of keys")
        merged = merge_config(merged, data)
    return merge_config(merged, parse_overrides(overrides))


def check_config(
    *,
    configfile: Sequence[str] = (),
    config: Sequence[str] = (),
    schema: str | None = None,
    print_json: bool = False,
) -> None:
    """Validate the full study's config with ``configfile`` and ``config`` merged on top, against
    ``schema`` (default the one shipped with fowt); print a summary (and the resolved study as JSON)."""
    from fowt.pipeline import config as cfg

    merged = load_study_config([cfg.default_config_path(), *configfile], config)
    study = cfg.validate_config(merged, load_yaml(schema or cfg.default_schema_path(), empty={}))
    print(
        f"config ok: {study.n_trials} trials in {len(study.blocks())} blocks of {study.block_size}; "
        f"preset {study.physics.name}; simulation hash {study.simulation_hash}"
    )
    for warning in study.warnings():
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    if print_json:
        print(json.dumps(study.study_spec(), indent=2, sort_keys=True))
