"""``python -m fowt``: the ``fowt`` command, for environments without its console script."""

from .cli import main

raise SystemExit(main())
