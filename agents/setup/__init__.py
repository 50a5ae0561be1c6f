"""Setting up a new enclosure: the start pose, the repelling fields and the route, searched.

Two strategies. :func:`setup_scene` (in :mod:`agents.setup.run`) runs the search with Optuna
(the ``setup`` extra); :mod:`agents.setup.space` is what it searches, :mod:`agents.setup.objective`
how it scores a trial, :mod:`agents.setup.diagnosis` what it says when nothing works, and
:mod:`agents.setup.naming` how its report names the parameters. :func:`setup_with_fallback`
(in :mod:`agents.setup.fallback`, what ``armbox setup`` runs) tries longer links, one link
more and other bases when the design cannot be set up. :func:`calibrate` (in
:mod:`agents.setup.calibrate`, ``armbox calibrate``) tries a grid of field settings for the
scene's own start pose and route, without Optuna. Units: cm, rad.
"""

from agents.setup.calibrate import CalibrationResult, CalibrationRow, apply_fields, calibrate
from agents.setup.fallback import FallbackResult, setup_with_fallback
from agents.setup.run import SetupError, SetupResult, SetupSettings, TrialRecord, setup_scene

__all__ = [
    "CalibrationResult",
    "CalibrationRow",
    "FallbackResult",
    "SetupError",
    "SetupResult",
    "SetupSettings",
    "TrialRecord",
    "apply_fields",
    "calibrate",
    "setup_scene",
    "setup_with_fallback",
]
