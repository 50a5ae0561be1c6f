"""Setting up a new enclosure: the start pose, the repelling fields and the route, searched.

:func:`setup_scene` (in :mod:`agents.setup.run`) runs the search with Optuna (the ``setup``
extra); :mod:`agents.setup.space` is what it searches, :mod:`agents.setup.objective` how it
scores a trial, :mod:`agents.setup.diagnosis` what it says when nothing works. Units: cm, rad.
"""

from agents.setup.run import SetupError, SetupResult, SetupSettings, TrialRecord, setup_scene

__all__ = ["SetupError", "SetupResult", "SetupSettings", "TrialRecord", "setup_scene"]
