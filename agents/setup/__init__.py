"""Setting up a new enclosure: the start pose, the repelling fields and the route, searched.

:func:`setup_scene` (in :mod:`agents.setup.run`) runs the search with Optuna (the ``setup``
extra); :mod:`agents.setup.space` is what it searches, :mod:`agents.setup.objective` how it
scores a trial, :mod:`agents.setup.diagnosis` what it says when nothing works, and
:mod:`agents.setup.naming` how its report names the parameters. :func:`setup_with_fallback`
(in :mod:`agents.setup.fallback`, what ``armbox setup`` runs) tries longer links, one link
more and other bases when the design cannot be set up. Units: cm, rad.
"""

from agents.setup.fallback import FallbackResult, setup_with_fallback
from agents.setup.run import SetupError, SetupResult, SetupSettings, TrialRecord, setup_scene

__all__ = [
    "FallbackResult",
    "SetupError",
    "SetupResult",
    "SetupSettings",
    "TrialRecord",
    "setup_scene",
    "setup_with_fallback",
]
