"""The package's layers: imports point down only, and the config loads light.

Layers, lowest first (``docs/architecture.md``): a module may import its own layer and the layers
below it, never one above. The numba kernel imports nothing of fowt but itself and the model's
constants.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "fowt"
LAYERS: tuple[tuple[str, ...], ...] = (
    ("fowt.errors", "fowt.variables", "fowt.palette", "fowt.checksums"),
    ("fowt.model.constants", "fowt.model.kernel"),
    ("fowt.model",),
    ("fowt.inputs",),
    ("fowt.spec", "fowt.simulate", "fowt.store"),
    ("fowt.analysis",),
    ("fowt.figures", "fowt.interop", "fowt.plot"),
    ("fowt.pipeline", "fowt.dashboard"),
    ("fowt.cli", "fowt.__main__", "fowt.reruns", "fowt"),
)


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> int:
    """The layer of ``module``: that of the longest prefix listed in LAYERS."""
    best, best_len = None, -1
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    assert best is not None, f"{module} is in no layer of tests/test_layers.py"
    return best


def fowt_imports(path: Path) -> set[str]:
    """The fowt modules ``path`` imports (``from fowt.x import y`` counts as fowt.x.y if that is a module)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.split(".")[0] == "fowt")
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "fowt":
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                is_module = (SRC.parent / (candidate.replace(".", "/") + ".py")).exists() or (
                    SRC.parent / candidate.replace(".", "/") / "__init__.py").exists()
                found.add(candidate if is_module else node.module)
    return found


MODULES = sorted(SRC.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_point_down(path):
    own = module_name(path)
    upward = sorted(m for m in fowt_imports(path) if layer_of(m) > layer_of(own))
    assert not upward, f"{own} (layer {layer_of(own)}) imports higher layers: {upward}"


def test_the_kernel_imports_only_itself_and_the_constants():
    for path in sorted((SRC / "model" / "kernel").glob("*.py")):
        outside = sorted(m for m in fowt_imports(path)
                         if not m.startswith("fowt.model.kernel") and m != "fowt.model.constants")
        assert not outside, f"{module_name(path)} imports {outside}"


def test_no_import_circle_between_modules():
    graph = {module_name(p): {m for m in fowt_imports(p)} for p in MODULES}
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for child in sorted(graph.get(node, ())):
            if child not in graph or child == node:
                continue
            if state.get(child) == 1:
                raise AssertionError("import circle: " + " -> ".join(trail[trail.index(child):] + [child]))
            if child not in state:
                visit(child, trail + [child])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


#: Modules still over the size limit, each to be split by idea; none may be added.
STILL_TOO_LONG: set[str] = set()


def test_at_most_a_dozen_modules_at_the_top_and_none_over_800_lines():
    top = sorted(p.name for p in SRC.glob("*.py"))
    assert len(top) <= 12, top
    long = {module_name(p) for p in MODULES if len(p.read_text().splitlines()) > 800}
    assert long <= STILL_TOO_LONG, sorted(long - STILL_TOO_LONG)
    assert long == STILL_TOO_LONG, f"split already: remove {sorted(STILL_TOO_LONG - long)} from STILL_TOO_LONG"


def test_validating_the_config_loads_neither_numba_nor_xarray_nor_matplotlib():
    code = (
        "import sys\n"
        "from fowt.pipeline import config\n"
        "import yaml\n"
        "study = config.validate_config(yaml.safe_load(config.default_config_path().read_text()),\n"
        "                               yaml.safe_load(config.default_schema_path().read_text()))\n"
        "assert study.simulation_hash\n"
        "print(sorted(m for m in ('numba', 'xarray', 'matplotlib', 'dask', 'zarr') if m in sys.modules))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
