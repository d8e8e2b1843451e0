"""The dashboard page as ``panel serve`` runs it, once per browser session (``fowt dashboard [RESULTS]``)."""

import sys

from fowt.dashboard.views import servable_page

servable_page(sys.argv[1:])
