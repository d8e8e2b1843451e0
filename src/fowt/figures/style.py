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
import textwrap
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fowt.errors import FowtInputError
from fowt.palette import COLORS  # noqa: F401  (the figures use plotting.COLORS)
from fowt.variables import CHANNEL_NOTES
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


def channel_title(name: str) -> str:
    """A channel panel's title: its name. The long names that explain a convention at length are
    said whole by :func:`add_channel_notes`' caption instead of being cut to fit a panel."""
    return name.replace("_", " ")


def channel_notes(names: Iterable[str]) -> list[str]:
    """``"surge: positive downwind."``: the :data:`fowt.variables.CHANNEL_NOTES` of ``names`` that have one."""
    return [f"{channel_title(name)}: {CHANNEL_NOTES[name]}" for name in dict.fromkeys(names) if name in CHANNEL_NOTES]


#: Font size of a figure's caption (below everything else).
CAPTION_FONTSIZE = 7.0


def add_caption(fig: Figure, lines: Sequence[str]) -> None:
    """``lines`` under the figure, left-aligned, each wrapped to the figure's width, nothing cut.

    The caption is the figure's ``supxlabel`` (the panels carry their own x labels) because
    constrained layout reserves room for that at the bottom, so the caption never sits on an
    axes. A figure-level legend must then not be at the bottom too: layout gives both the same
    margin. Put it at the right (``loc="outside right upper"``).
    """
    if not lines:
        return
    # a 7 pt character is about 0.5 em wide on average; 0.9 of the figure's width leaves a margin
    width = max(40, int(0.9 * fig.get_figwidth() * 72 / (0.5 * CAPTION_FONTSIZE)))
    text = "\n".join(textwrap.fill(line, width, subsequent_indent="  ", break_on_hyphens=False) for line in lines)
    fig.supxlabel(text, x=0.01, ha="left", fontsize=CAPTION_FONTSIZE, color="0.25", linespacing=1.3)


def add_channel_notes(fig: Figure, names: Iterable[str]) -> None:
    """A caption with the notes of the channels ``names`` (:func:`channel_notes`), if any."""
    add_caption(fig, channel_notes(names))


def legend_outside(ax: Any, **kwargs: Any) -> Any:
    """The axes' legend to the right of it, top-aligned, off the data (constrained layout makes room)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kwargs)


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The project's rcParams, for the duration of the block."""
    with matplotlib.rc_context(STYLE):
        yield


def blank_figure(size: tuple[float, float]) -> Figure:
    """An empty ``size`` (inches) figure with constrained layout on the Agg canvas, for layouts
    :func:`new_figure`'s grid cannot make (subfigures, panels spanning columns)."""
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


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
    fig = blank_figure((panel_size[0] * ncols, panel_size[1] * nrows + 0.6))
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
