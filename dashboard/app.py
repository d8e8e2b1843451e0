"""fowt dashboard: ``panel serve dashboard/app.py [--args RESULTS]`` (or ``fowt dashboard RESULTS``).

Thin: everything lives in :mod:`fowt.dashboard`. Opens ``RESULTS`` (default ``./results``)
through its catalog (a folder with a ``studies.json``: its studies); ``?trial=N`` in the URL
opens trial N, ``?study=NAME`` and ``?compare=NAME`` a study and the one drawn beside it.
"""

import sys

from fowt.dashboard.views import servable_page

servable_page(sys.argv[1:])
