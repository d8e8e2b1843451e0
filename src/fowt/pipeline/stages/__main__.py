"""``python -m fowt.pipeline.stages COMMAND ...``: the stage commands without the console script."""

from fowt.pipeline.stages.commands import main

raise SystemExit(main())
