"""``python -m fowt``: the ``fowt`` command, for environments without its console script."""

from fowt.cli import main

raise SystemExit(main())
