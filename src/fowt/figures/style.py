"""Shared matplotlib helpers: Agg rendering, one style, CF-aware labels, atomic saving.

Figures are built with :class:`matplotlib.figure.Figure` directly (never ``pyplot``), so nothing
here touches the global backend or pyplot's figure registry; they render through the Agg canvas
and are safe in worker threads and on headless machines. Every figure goes through
:func:`save_figure`, which writes a temporary file beside the target and renames it into place
(``os.replace``), so a reader or a build system never sees a half-written image.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator, Mapping

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fowt.errors import FowtInputError
from fowt.palette import COLORS  # noqa: F401  (the figures use plotting.COLORS)
from fowt.variables import VARIABLE_ORDER, inverse_units, ordered_variables  # noqa: F401  (re-exported for the figures)

#: rcParams applied while a figure is built and saved.
STYLE: dict[str, Any] = {
    "font.size": 8.5,
    "axes.titlesize": 9,
    "axes.labelsize": 8.5,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.0,
    "savefig.bbox": "tight",
    "figure.dpi": 100,
}

#: Colours shared by the figures (ensemble bands, state / maxima / minima PDFs, cases).
CYCLE: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b")


_UMASK = os.umask(0o022)
os.umask(_UMASK)

#: Image formats :func:`save_figure` accepts (by file suffix).
FORMATS: tuple[str, ...] = ("png", "pdf", "svg")


def label(attrs: Mapping[str, Any] | Any, fallback: str = "", *, units: str | None = None) -> str:
    """An axis label ``"long_name [units]"`` from CF attrs (a mapping or anything with ``.attrs``).

    ``units`` overrides the attrs' unit; a missing long name falls back to ``fallback`` with
    underscores as spaces; a missing or dimensionless (``"1"``) unit is left out.
    """
    if not isinstance(attrs, Mapping):
        fallback = fallback or str(getattr(attrs, "name", "") or "")
        attrs = getattr(attrs, "attrs", {}) or {}
    name = str(attrs.get("long_name") or fallback.replace("_", " ")).strip()
    unit = units if units is not None else attrs.get("units")
    if unit in (None, "", "1"):
        return name
    return f"{name} [{unit}]"


def panel_title(attrs: Mapping[str, Any], fallback: str, max_chars: int = 48) -> str:
    """A panel title: the long name (or ``fallback``), shortened with an ellipsis past ``max_chars``."""
    text = str(attrs.get("long_name") or fallback.replace("_", " "))
    return text if len(text) <= max_chars else text[: max_chars - 1].rstrip() + "…"


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The project's rcParams, for the duration of the block."""
    with matplotlib.rc_context(STYLE):
        yield


def new_figure(
    n_panels: int,
    *,
    ncols: int | None = None,
    panel_size: tuple[float, float] = (4.2, 2.0),
    sharex: bool | str = False,
    sharey: bool | str = False,
    xlabel: str | None = None,
) -> tuple[Figure, list[Any]]:
    """A figure with ``n_panels`` axes on a grid (row-major); unused grid cells are removed.

    ``xlabel`` labels the lowest panel of each column.

    Call inside :func:`style` so that the style applies to the axes created here.
    """
    if n_panels < 1:
        raise FowtInputError("figure: nothing to plot (no panels)")
    if ncols is None:
        ncols = 1 if n_panels <= 3 else (2 if n_panels <= 8 else 3)
    ncols = max(1, min(ncols, n_panels))
    nrows = math.ceil(n_panels / ncols)
    fig = Figure(figsize=(panel_size[0] * ncols, panel_size[1] * nrows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(nrows, ncols, sharex=sharex, sharey=sharey, squeeze=False)
    axes = [ax for row in grid for ax in row]
    for ax in axes[n_panels:]:
        ax.remove()
    used = axes[:n_panels]
    for i, ax in enumerate(used):
        lowest = i + ncols >= n_panels
        if sharex:
            ax.tick_params(labelbottom=lowest)  # shared x: tick labels on the lowest panels only
        if xlabel and lowest:
            ax.set_xlabel(xlabel)
    return fig, used


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` atomically (temporary file in the same folder, then ``os.replace``).

    The format comes from the suffix (:data:`FORMATS`); the parent folder is created if needed.
    Returns the path written.
    """
    target = Path(path)
    fmt = target.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise FowtInputError(f"figure path: {str(target)!r} must end in one of {', '.join('.' + f for f in FORMATS)}")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle, style():
            fig.savefig(handle, format=fmt, dpi=dpi)
        os.chmod(tmp_name, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise
    return target
