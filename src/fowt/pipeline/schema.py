"""The JSON schema of the study config, generated from the model, and the English it is described in.

``src/fowt/data/config.schema.yaml`` (:func:`default_schema_path`) is the output of
:func:`schema_yaml`, generated from :class:`fowt.pipeline.study.StudyConfig`; never edit it by
hand. After changing the model::

    python -m fowt.pipeline.schema --write     # or: python -m fowt.pipeline.schema > src/fowt/data/config.schema.yaml
    python -m fowt.pipeline.schema --check     # exit status 1 if the shipped file is stale

(``tests/pipeline/test_config.py`` runs the check.) The schema is for editors and other tools;
fowt validates with the model itself. Its error messages describe what is allowed with
:func:`describe` of the field's part of this schema (:func:`subschema`).
"""

from __future__ import annotations

import argparse
import copy
import functools
import sys
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic.json_schema import GenerateJsonSchema

from fowt.pipeline.study import StudyConfig

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
SCHEMA_ID = "urn:fowt:study-config"
TITLE = "fowt study configuration"
HEADER = (
    "# Generated from fowt.pipeline.study.StudyConfig by `python -m fowt.pipeline.schema --write`: do not edit.\n"
    "# Defaults, ranges and descriptions live next to the fields of the model.\n"
)


def default_schema_path() -> Path:
    """The JSON schema of the study config, shipped with the package."""
    return Path(str(resources.files("fowt").joinpath("data", "config.schema.yaml")))


class _Generator(GenerateJsonSchema):
    """Pydantic's JSON schema without a title per field (the key is its name)."""

    def field_title_should_be_set(self, schema: Any) -> bool:
        return False


def _inline(node: Any, defs: Mapping[str, Any]) -> Any:
    """``node`` with every ``$ref`` to ``$defs`` replaced by its target, and without model titles."""
    if isinstance(node, list):
        return [_inline(item, defs) for item in node]
    if not isinstance(node, dict):
        return node
    if "$ref" in node:
        target = defs[node["$ref"].rsplit("/", 1)[-1]]
        return _inline({**target, **{key: value for key, value in node.items() if key != "$ref"}}, defs)
    out: dict[str, Any] = {}
    for key, value in node.items():
        if key == "title":
            continue
        if key == "properties":  # its keys are field names, not schema keywords
            out[key] = {name: _inline(sub, defs) for name, sub in value.items()}
        elif key == "default":  # a value, not a schema
            out[key] = value
        elif key == "description":
            out[key] = " ".join(value.split())
        else:
            out[key] = _inline(value, defs)
    return _nullable(_ordered(out))


def _nullable(node: dict[str, Any]) -> dict[str, Any]:
    """``anyOf: [{type: T, ...}, {type: null}]`` as ``{type: [T, null], ...}`` (the same schema, flatter)."""
    options = node.get("anyOf")
    if not options or len(options) != 2 or {"type": "null"} not in options:
        return node
    (other,) = [option for option in options if option != {"type": "null"}]
    if not isinstance(other.get("type"), str) or "enum" in other or "const" in other:
        return node
    rest = {key: value for key, value in node.items() if key != "anyOf"}
    return _ordered({**other, **rest, "type": [other["type"], "null"]})


#: Schema keywords in the order a reader wants them; others follow in pydantic's order.
KEY_ORDER = (
    "$schema", "$id", "title", "description", "type", "enum", "const", "default", "minimum", "exclusiveMinimum",
    "maximum", "exclusiveMaximum", "minItems", "maxItems", "uniqueItems", "items", "x-allowed",
    "additionalProperties", "required", "properties",
)


def _ordered(node: dict[str, Any]) -> dict[str, Any]:
    rank = {key: index for index, key in enumerate(KEY_ORDER)}
    return dict(sorted(node.items(), key=lambda item: rank.get(item[0], len(rank))))


@functools.cache
def _generated() -> dict[str, Any]:
    raw = StudyConfig.model_json_schema(by_alias=True, mode="validation", schema_generator=_Generator)
    body = _inline({key: value for key, value in raw.items() if key != "$defs"}, raw.get("$defs", {}))
    return _ordered({"$schema": SCHEMA_DIALECT, "$id": SCHEMA_ID, "title": TITLE, **body})


def config_schema() -> dict[str, Any]:
    """The JSON schema (draft 2020-12) of the study config, every ``$ref`` inlined."""
    return copy.deepcopy(_generated())


def schema_yaml() -> str:
    """:func:`config_schema` as the YAML text of ``config.schema.yaml``."""
    import yaml

    class Dumper(yaml.SafeDumper):
        """Mappings in block style, lists of scalars (enums, types, required keys) in flow style."""

    def represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> Any:
        flow = all(not isinstance(item, (dict, list)) for item in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    Dumper.add_representer(list, represent_list)
    text = yaml.dump(config_schema(), Dumper=Dumper, sort_keys=False, allow_unicode=True, width=110, default_flow_style=False)
    return HEADER + text


# ----------------------------------------------------------------------------------------------
# Describing a field
# ----------------------------------------------------------------------------------------------


def field_name(path: Sequence[Any]) -> str:
    """``['analysis', 'bands', 'percentiles', 2]`` → ``analysis.bands.percentiles[2]``."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def _structure(node: Mapping[str, Any]) -> Mapping[str, Any]:
    """The mapping or list option of a nullable (``anyOf: [..., {type: null}]``) schema."""
    for option in node.get("anyOf", ()):
        if "properties" in option or "items" in option:
            return option
    return node


def subschema(schema: Mapping[str, Any], path: Sequence[Any]) -> Mapping[str, Any]:
    """The part of ``schema`` that describes the field at ``path`` (empty if there is none)."""
    node: Mapping[str, Any] = schema
    for part in path:
        node = _structure(node)
        if isinstance(part, int):
            node = node.get("items", {})
        elif part in node.get("properties", {}):
            node = node["properties"][part]
        else:  # a mapping of named entries (the studies)
            node = node.get("additionalProperties") if isinstance(node.get("additionalProperties"), Mapping) else {}
    return node


def properties(schema: Mapping[str, Any]) -> list[str]:
    """The keys a mapping schema allows, sorted."""
    return sorted(_structure(schema).get("properties", {}))


def describe(schema: Mapping[str, Any]) -> str:
    """A short English description of what a (sub)schema allows."""
    if "x-allowed" in schema:
        return str(schema["x-allowed"])
    if "enum" in schema:
        options = ", ".join("null" if v is None else repr(v) for v in schema["enum"])
        return f"one of {options}"
    if "const" in schema:
        return repr(schema["const"])
    if "anyOf" in schema or "oneOf" in schema:
        options = schema.get("anyOf") or schema.get("oneOf")
        return " or ".join(describe(option) for option in options)
    types = schema.get("type")
    if isinstance(types, list):
        parts = [describe({**schema, "type": t}) for t in types if t != "null"]
        text = " or ".join(parts)
        return text + " or null" if "null" in types else text
    if types == "null":
        return "null"
    if types == "boolean":
        return "true or false"
    if types in ("integer", "number"):
        noun = "an integer" if types == "integer" else "a number"
        return noun + _range_text(schema)
    if types == "string":
        return "a string" + (" (a file path)" if schema.get("format") == "path" else "")
    if types == "array":
        items = schema.get("items", {})
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        if lo is not None and lo == hi:
            head = f"a list of {lo} values"
        elif lo == 1:
            head = "a non-empty list of values"
        elif lo:
            head = f"a list of at least {lo} values"
        else:
            head = "a list of values"
        unique = ", no repeats" if schema.get("uniqueItems") else ""
        return f"{head}, each {describe(items) if items else 'a value'}{unique}"
    if types == "object":
        props = schema.get("properties")
        if props:
            return f"a mapping with keys {', '.join(sorted(props))}"
        return "a mapping"
    return "a valid value"


def _range_text(schema: Mapping[str, Any]) -> str:
    lo, hi = schema.get("minimum"), schema.get("maximum")
    xlo, xhi = schema.get("exclusiveMinimum"), schema.get("exclusiveMaximum")
    if lo is not None and hi is not None:
        return f" from {lo} to {hi}"
    parts = []
    if lo is not None:
        parts.append(f">= {lo}")
    if xlo is not None:
        parts.append(f"> {xlo}")
    if hi is not None:
        parts.append(f"<= {hi}")
    if xhi is not None:
        parts.append(f"< {xhi}")
    return " " + " and ".join(parts) if parts else ""


# ----------------------------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m fowt.pipeline.schema",
        description="Print the JSON schema of the study config, generated from fowt.pipeline.study.StudyConfig.",
    )
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--check", action="store_true", help="exit with status 1 if the shipped schema file differs")
    action.add_argument("--write", action="store_true", help="rewrite the shipped schema file")
    parser.add_argument("--path", type=Path, default=None, help="the schema file (default: the package's)")
    args = parser.parse_args(argv)

    import jsonschema

    jsonschema.validators.validator_for(config_schema()).check_schema(config_schema())  # a valid JSON schema
    text = schema_yaml()
    path = args.path or default_schema_path()
    if args.check:
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            print(f"{path} is not the schema generated from fowt.pipeline.study; run python -m fowt.pipeline.schema --write",
                  file=sys.stderr)
            return 1
        print(f"{path} is up to date")
        return 0
    if args.write:
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
        return 0
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
