"""``fowt.reruns``: the controlled re-runs where the README documents them (:mod:`fowt.analysis.reruns`)."""

from fowt.analysis.reruns import *  # noqa: F403
from fowt.analysis.reruns import __all__  # noqa: F401
