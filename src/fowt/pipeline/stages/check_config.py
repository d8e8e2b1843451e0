"""``fowt check-config``: validate a study config as the Snakefile does, without Snakemake."""

from __future__ import annotations

import contextlib
import functools
import json
import os
import re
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
    ``KEY=VALUE`` with a top-level key; then the results folder of the working directory
    (``--directory``) as the Snakefile checks it (:func:`check_results_folder`). Returns the exit
    status (0: let Snakemake run)."""
    import argparse

    import yaml

    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--configfile", "--configfiles", nargs="+", action="extend", default=[])
    parser.add_argument("--config", "-C", nargs="+", action="extend", default=[])
    parser.add_argument("--directory", "-d", default=".")
    known, _ = parser.parse_known_args(list(argv))
    try:
        # The Snakefile's default config first (fowt.pipeline.config.default_config_path(), without
        # importing the study model): a key given twice there is refused before Snakemake starts.
        documents = [load_yaml(str(resources.files("fowt").joinpath("data", "config.yaml")))]
        for path in known.configfile:
            documents.append(load_yaml(path))
            if not isinstance(documents[-1], dict):
                raise FowtInputError(f"config: {path} is not a mapping of keys; a config file must be one")
        allow = next((d[ALLOW_FOREIGN_RESULTS] for d in reversed(documents) if ALLOW_FOREIGN_RESULTS in d), False)
        for item in known.config:
            key, text = config_entry(item)
            if key == ALLOW_FOREIGN_RESULTS:
                with contextlib.suppress(yaml.YAMLError):
                    allow = yaml.safe_load(text)
        check_results_folder(os.path.normpath(os.path.join(known.directory, RESULTS_FOLDER)), allow=allow is True)
    except FowtInputError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


# ----------------------------------------------------------------------------------------------
# The results folder: a study starts only in one that holds nothing but fowt's own files
# ----------------------------------------------------------------------------------------------

#: The results folder of a run, relative to its working directory (fowt.pipeline.layout.RESULTS).
RESULTS_FOLDER = "results"
#: The config key (StudyConfig.allow_foreign_results) that lets a study start beside other files.
ALLOW_FOREIGN_RESULTS = "allow_foreign_results"
#: How many of the files fowt did not write the refusal names.
FOREIGN_SHOWN = 5
#: Files fowt or Snakemake keep beside the products: a folder's marker (fowt.store.FOLDER_MARKER),
#: Snakemake's stamp in a folder output, and the report (``snakemake --report results/report.html``).
OWN_NAMES = frozenset({".fowt", ".snakemake_timestamp"})
REPORT_NAMES = frozenset({"report.html", "report.zip"})
#: Writers' temporaries: ``<name>.tmp-<pid>`` and ``<name>.old-<pid>`` (fowt.store.atomic_path, a
#: figure's ``.<stem>.tmp-<pid>.png``) and ``.<name>.<random>.tmp`` (fowt.figures.style.save_figure).
TEMPORARY = re.compile(r".*\.(tmp|old)-\d+(\.\w+)?|\..+\.tmp")


def _template_regex(template: str) -> re.Pattern[str]:
    """A product path template (``events/{event}/reruns``) as a regular expression, a field within one component."""
    pieces = re.split(r"\{[^}]*\}", template)
    return re.compile("[^/]+".join(re.escape(piece) for piece in pieces))


@functools.cache
def _fowt_layout() -> tuple[tuple[re.Pattern[str], ...], tuple[re.Pattern[str], ...]]:
    """(the products beside the studies' folders, the folders the products of a study lie in)."""
    from fowt.pipeline import products

    beside = tuple(_template_regex(p.path) for p in products.of_scope(products.COMPARISON))
    parents = {"/".join(p.path.split("/")[:depth])
               for p in products.PRODUCTS for depth in range(1, p.path.count("/") + 1)}
    return beside, tuple(_template_regex(parent) for parent in sorted(parents))


def _empty(folder: str) -> bool:
    with os.scandir(folder) as entries:
        return next(entries, None) is None


def foreign_results(results: str | os.PathLike, limit: int = FOREIGN_SHOWN + 1) -> list[str]:
    """Up to ``limit`` entries of the folder ``results`` (paths relative to it; a folder's end in ``/``)
    that are neither fowt's products nor written by fowt, in name order.

    fowt's: a path :func:`fowt.pipeline.products.identify` names, with whatever lies inside it; the
    folders those paths lie in; the products beside the studies' folders of a run of several studies
    (``studies.json``, ``comparison/``, ``catalog/``) and each study's folder, checked as a results folder
    of its own; a store or folder marked as fowt's (:func:`fowt.store.written_by_fowt`); fowt's markers,
    Snakemake's stamps, writers' temporaries and the report. Empty folders are nobody's.
    """
    from fowt.pipeline import products
    from fowt.store import written_by_fowt

    beside, parents = _fowt_layout()
    found: list[str] = []

    def visit(folder: str, shown: str, relative: str, top: bool, beside_studies: bool) -> None:
        for entry in sorted(os.scandir(folder), key=lambda e: e.name):
            if len(found) >= limit:
                return
            name, path = entry.name, f"{relative}{entry.name}"
            if name in OWN_NAMES or TEMPORARY.fullmatch(name) or (top and name in REPORT_NAMES):
                continue
            if products.identify(path) is not None or (beside_studies and any(r.fullmatch(path) for r in beside)):
                continue
            if not entry.is_dir(follow_symlinks=False):
                found.append(f"{shown}{name}")
            elif any(r.fullmatch(path) for r in parents):
                visit(entry.path, f"{shown}{name}/", f"{path}/", False, beside_studies)
            elif written_by_fowt(entry.path) or _empty(entry.path):
                continue
            elif top:  # a study's folder of a run of several studies: a results folder of its own
                visit(entry.path, f"{shown}{name}/", "", False, False)
            else:
                found.append(f"{shown}{name}/")

    visit(os.fspath(results), "", "", True, True)
    return found


def check_results_folder(results: str | os.PathLike = RESULTS_FOLDER, *, allow: bool = False) -> None:
    """Refuse, in one line listing a few of them, to start a study in ``results`` if it holds files
    fowt did not write (:func:`foreign_results`): a study replaces what lies at its products' paths
    and deletes what is in its folders. ``allow`` (``allow_foreign_results``) starts it all the same."""
    if allow or not os.path.isdir(results):
        return
    try:
        found = foreign_results(results)
    except OSError as exc:
        raise FowtInputError(f"results: cannot read {results} ({exc.strerror or exc})") from None
    if found:
        shown = ", ".join(os.path.join(results, path) for path in found[:FOREIGN_SHOWN])
        more = " and more" if len(found) > FOREIGN_SHOWN else ""
        raise FowtInputError(
            f"{results}/ holds files fowt did not write ({shown}{more}), and a study may replace or "
            f"delete what is in its results folder; move them elsewhere, or start anyway with "
            f"--config {ALLOW_FOREIGN_RESULTS}=true"
        )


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
