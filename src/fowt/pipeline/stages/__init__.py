"""The pipeline's stage commands (``fowt seeds``, ``fowt simulate-block``, ... ``fowt catalog``).

Snakemake rules (``workflow/rules/*.smk``) shell out to these; each one reads its inputs, calls the
library, and writes its outputs atomically. Each stage is a plain function with keyword arguments;
the command line is generated from the table of stages (:data:`~fowt.pipeline.stages.commands.STAGES`):
:func:`register` adds them to the ``fowt`` command's subparsers, and ``python -m
fowt.pipeline.stages`` runs them without the console script. Bad input prints one
``fowt: error: …`` line and exits with status 2.

- :mod:`.common`: one-line errors, JSON arguments, the log, provenance, CF checks, writers;
- :mod:`.check_config`: ``check-config``;
- :mod:`.simulation`: ``seeds``, ``rotor-table``, ``write-json``, ``simulate-block``, ``ensemble``;
- :mod:`.analyses`: ``bands``, ``distributions``, ``steady``, ``kd-sweep``, ``extremes``, ``heave-pitch``;
- :mod:`.loads`: ``loads`` (damage-equivalent loads);
- :mod:`.events`: event ids, ``events`` (the checkpoint), ``event-figures``, ``event-spectra``, ``event-reruns``;
- :mod:`.gather`: ``spectra-store``, ``reruns-store`` (the stores over all events);
- :mod:`.comparison`: ``compare-studies`` (several studies against a baseline);
- :mod:`.catalog`: ``catalog``;
- :mod:`.commands`: the table of stages and the parsers made from it.

Heavy imports (xarray, zarr, numba) happen inside the stages, so ``fowt check-config`` and the
Snakefile, which import this package, stay fast.
"""

from fowt.pipeline.stages.commands import STAGES, build_parser, main, register
from fowt.pipeline.stages.events import EVENT_ID_PATTERN, event_id, event_params, read_event_rows, seconds_tag

__all__ = [
    "EVENT_ID_PATTERN",
    "STAGES",
    "build_parser",
    "event_id",
    "event_params",
    "main",
    "read_event_rows",
    "register",
    "seconds_tag",
]
