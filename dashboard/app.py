"""fowt dashboard: ``panel serve dashboard/app.py [--args RESULTS]``.

Thin: everything lives in :mod:`fowt.dashboard`. Opens ``RESULTS`` (default ``./results``, else
the checkout's ``results/``) through its catalog; ``?trial=N`` in the URL opens trial N.
"""

import sys
from pathlib import Path

import panel as pn

from fowt.dashboard import build_app, default_results_dir, trial_from_query

results = default_results_dir(sys.argv[1:])
if len(sys.argv) < 2 and not results.exists():
    results = Path(__file__).resolve().parents[1] / "results"

build_app(results, trial=trial_from_query(pn.state.session_args)).servable(title="fowt dashboard")
