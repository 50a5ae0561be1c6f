"""Set-up by a grid: a scene's repelling fields by repeated trial trajectories (paper section 3).

One strategy of the set-up (:mod:`agents.setup`), the simplest: where
:func:`~agents.setup.run.setup_scene` searches the start pose, the fields and the route with
Optuna, :func:`calibrate` tries a small grid of field settings only, keeping the scene's start
pose and route. The paper finds the repelling-velocity magnitudes "by repeated trial
trajectories": the scene's initial design is run through its test trajectory under each field
setting of the grid, and the setting under which it completes the trajectory without contact
(``success``) with the lowest mean COAR is kept.

The grid: field strengths (required), and optionally thicknesses, repelling angles and
exponents. Each grid point sets the fields of *all* primitives together:

* strength: the ``[fields]`` default becomes the value and every primitive's own strength is
  scaled by the same factor (so uniform fields all become the value; a default of 0 sets all);
* thickness and exponent: every primitive gets the value;
* repelling angle: every primitive gets the value, except ``holds_target`` primitives, which
  keep 90 degrees (paper, note to Fig. 8).

A grid dimension given as None keeps the scene's own values. Grid order is
``itertools.product(strengths, thicknesses, angles, exponents)``; ties in COAR go to the first.

From the command line: ``armbox calibrate SCENE [--out FILE] [--strengths ...]`` (an alias
that prints the call it runs). Needs no extra (no Optuna).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from armbox_gym.core.files import atomic_write_text
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.scene.model import REPELLING_ANGLES_DEG, Field, Scene
from armbox_gym.scene.toml_io import write_scene
from armbox_gym.sim.evaluation import evaluate_design

__all__ = ["CalibrationResult", "CalibrationRow", "apply_fields", "calibrate"]


@dataclass(frozen=True)
class CalibrationRow:
    """One grid point tried.

    Attributes:
        strength: the ``[fields]`` default strength tried (primitives scaled with it).
        thickness: the thickness given to all fields, or None (the scene's own).
        angle_deg: the repelling angle given to all non-target fields, or None.
        exponent: the exponent given to all fields, or None.
        outcome: how the design's test trajectory ended.
        coar: its mean COAR (NaN unless completed).
        steps: S02 (or the steps simulated if incomplete).
        message: the evaluation's message.
    """

    strength: float
    thickness: float | None
    angle_deg: float | None
    exponent: float | None
    outcome: Outcome
    coar: float
    steps: int
    message: str

    @property
    def succeeded(self) -> bool:
        """Whether the trajectory was a success (completed with no contact)."""
        return self.outcome is Outcome.SUCCESS

    def settings(self) -> str:
        """The grid point as ``key=value`` text (None dimensions left out)."""
        parts = [f"strength={self.strength:g}"]
        for key in ("thickness", "angle_deg", "exponent"):
            v = getattr(self, key)
            if v is not None:
                parts.append(f"{key}={v:g}")
        return " ".join(parts)


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`calibrate` found.

    Attributes:
        succeeded: whether any grid point made the design succeed.
        scene: the best scene (lowest COAR among successes), or None if nothing succeeded.
        evaluation: the design's evaluation in the best scene, or None.
        best: index of the best row in ``rows``, or None.
        rows: every grid point tried, in grid order (:meth:`failure_summary` says where the
            failing ones failed).
        design: the design calibrated for.
        source: the name of the scene calibrated.
        message: a one-line summary (says clearly when nothing succeeded).
    """

    succeeded: bool
    scene: Scene | None
    evaluation: Evaluation | None
    best: int | None
    rows: tuple[CalibrationRow, ...]
    design: tuple[float, ...]
    source: str
    message: str

    @property
    def best_row(self) -> CalibrationRow | None:
        """The best row, or None if nothing succeeded."""
        return None if self.best is None else self.rows[self.best]

    def outcome_counts(self) -> dict[Outcome, int]:
        """How many grid points ended in each outcome, most frequent first (ties: enum order)."""
        counts = Counter(r.outcome for r in self.rows)
        order = list(Outcome)
        return dict(sorted(counts.items(), key=lambda kv: (-kv[1], order.index(kv[0]))))

    def common_failure(self) -> tuple[Outcome, str, int, tuple[int, int]] | None:
        """Where most failing grid points failed: the most frequent (outcome, message).

        Returns:
            (outcome, message, how many grid points, (first, last) step they stopped at), or
            None if every grid point succeeded. Ties go to the first in grid order.
        """
        failed = [r for r in self.rows if not r.succeeded]
        if not failed:
            return None
        groups = Counter((r.outcome, r.message) for r in failed)
        (outcome, message), n = max(groups.items(), key=lambda kv: kv[1])  # first max wins
        steps = [r.steps for r in failed if (r.outcome, r.message) == (outcome, message)]
        return outcome, message, n, (min(steps), max(steps))

    def failure_summary(self) -> str:
        """One line: the outcome counts and the most common failure (its step and message).

        >>> from armbox_gym.core.types import Outcome
        >>> row = CalibrationRow(0.3, None, None, 1.0, Outcome.CRASH, math.nan, 14, "hit")
        >>> ok = dataclasses.replace(row, outcome=Outcome.SUCCESS, coar=0.3, steps=90)
        >>> res = CalibrationResult(False, None, None, None, (row, row, ok), (1.0,), "s", "")
        >>> print(res.failure_summary())
        outcomes: 2 crash, 1 success; most common failure: crash at step 14, 'hit' (2 of 3 settings)
        """
        counts = ", ".join(f"{n} {o.value}" for o, n in self.outcome_counts().items())
        common = self.common_failure()
        if common is None:
            return f"outcomes: {counts}"
        outcome, message, n, (first, last) = common
        at = f"step {first}" if first == last else f"steps {first}-{last}"
        return (
            f"outcomes: {counts}; most common failure: {outcome.value} at {at}, {message!r} "
            f"({n} of {len(self.rows)} settings)"
        )

    def report(self) -> str:
        """A short human-readable report: the summary, where it failed, everything tried."""
        lines = [
            f"calibration of scene {self.source!r}, design {list(self.design)}",
            self.message,
            self.failure_summary(),
            "",
            f"{'':2}{'settings':<52} {'outcome':<12} {'COAR':>7} {'S02':>5}  message",
        ]
        for i, r in enumerate(self.rows):
            mark = "* " if i == self.best else "  "
            coar = format_measure(r.coar, 3)
            lines.append(
                f"{mark}{r.settings():<52} {r.outcome.value:<12} {coar:>7} {r.steps:>5}  "
                f"{r.message}"
            )
        return "\n".join(lines) + "\n"


def apply_fields(
    scene: Scene,
    strength: float,
    thickness: float | None = None,
    angle_deg: float | None = None,
    exponent: float | None = None,
) -> Scene:
    """The scene with all its fields set to one grid point (see the module docstring).

    Raises:
        SceneError: if the resulting scene is invalid.
    """
    base = scene.fields.strength
    scale = strength / base if base > 0 else None

    def change(f: Field, holds_target: bool) -> Field:
        kw: dict[str, float] = {"strength": f.strength * scale if scale is not None else strength}
        if thickness is not None:
            kw["thickness"] = thickness
        if exponent is not None:
            kw["exponent"] = exponent
        if holds_target:
            kw["angle_deg"] = 90.0
        elif angle_deg is not None:
            kw["angle_deg"] = angle_deg
        return dataclasses.replace(f, **kw)

    prims = tuple(
        dataclasses.replace(p, field=change(p.field, p.holds_target)) for p in scene.primitives
    )
    return scene.replace(primitives=prims, fields=change(scene.fields, False))


def _check_grid(name: str, values: Sequence[float], *, positive: bool) -> tuple[float, ...]:
    vals = tuple(float(v) for v in values)
    if not vals:
        raise ValueError(f"{name}: the grid needs at least one value")
    for v in vals:
        if not math.isfinite(v):
            raise ValueError(f"{name}: {v} must be finite")
        if v <= 0 if positive else v < 0:
            raise ValueError(f"{name}: {v} must be {'> 0' if positive else '>= 0'}")
    return vals


def calibrate(
    scene: Scene,
    design: Sequence[float] | None = None,
    *,
    strengths: Sequence[float] = (0.2, 0.3, 0.5, 0.8, 1.0),
    thicknesses: Sequence[float] | None = None,
    angles: Sequence[float] | None = None,
    exponents: Sequence[float] | None = (1.0, 2.0),
    out: str | Path | None = None,
    progress: bool = False,
) -> CalibrationResult:
    """Search field settings for which ``design`` succeeds with the lowest mean COAR.

    Args:
        scene: the scene to calibrate (a :class:`Scene`, or a shipped scene's name / a path).
        design: link lengths, cm; default the scene's initial design.
        strengths: field strengths V_j to try (>= 0); all primitives are scaled together.
        thicknesses: field thicknesses to try (cm, > 0), or None to keep the scene's.
        angles: repelling angles to try (from -90, -45, 0, 45, 90) for the primitives that do
            not hold the target, or None to keep the scene's.
        exponents: exponents E to try (> 0), or None to keep the scene's.
        out: if given, write the best scene's TOML there (with a header comment) and the
            report next to it (``<out>.report.txt``). Never the input scene's own file. When
            nothing succeeds the scene is not written (a file already at ``out`` is left as
            it was) but the report is.
        progress: print each grid point's result to stderr as it is tried.

    Returns:
        The result; ``succeeded`` is False (and ``scene`` None) if no grid point succeeded.

    Raises:
        ValueError: for an empty or invalid grid, or if ``out`` is the input scene's file.
    """
    if not isinstance(scene, Scene):
        from armbox_gym.scene.library import load_scene

        scene = load_scene(scene)
    out_path = Path(out) if out is not None else None
    if out_path is not None and scene.path is not None:
        if out_path.resolve() == Path(scene.path).resolve():
            raise ValueError(f"refusing to overwrite the input scene file {scene.path}")
    s_grid = _check_grid("strengths", strengths, positive=False)
    t_grid: tuple[float | None, ...] = (
        (None,) if thicknesses is None else _check_grid("thicknesses", thicknesses, positive=True)
    )
    e_grid: tuple[float | None, ...] = (
        (None,) if exponents is None else _check_grid("exponents", exponents, positive=True)
    )
    a_grid: tuple[float | None, ...] = (None,)
    if angles is not None:
        a_grid = tuple(float(a) for a in angles)
        if not a_grid:
            raise ValueError("angles: the grid needs at least one value")
        for a in a_grid:
            if a not in REPELLING_ANGLES_DEG:
                raise ValueError(f"angles: {a} is not one of {REPELLING_ANGLES_DEG}")
    lengths = tuple(float(v) for v in (scene.initial_design if design is None else design))

    rows: list[CalibrationRow] = []
    best: int | None = None
    best_scene: Scene | None = None
    best_eval: Evaluation | None = None
    for st, th, an, ex in itertools.product(s_grid, t_grid, a_grid, e_grid):
        trial = apply_fields(scene, st, th, an, ex)
        ev = evaluate_design(trial, lengths)
        row = CalibrationRow(st, th, an, ex, ev.outcome, ev.coar, ev.steps, ev.message)
        rows.append(row)
        if progress:
            print(
                f"{row.settings()}: {row.outcome.value} COAR={format_measure(row.coar, 3)} "
                f"S02={row.steps}",
                file=sys.stderr,
            )
        if row.succeeded and (best is None or row.coar < rows[best].coar):
            best, best_scene, best_eval = len(rows) - 1, trial, ev

    name = scene.name
    if best is None:
        message = (
            f"no setting succeeded: the design failed under all {len(rows)} field settings "
            "tried; widen the grid or change the initial pose"
        )
    else:
        r = rows[best]
        n_ok = sum(x.succeeded for x in rows)
        message = (
            f"best of {n_ok} succeeding settings out of {len(rows)}: {r.settings()} "
            f"(COAR {r.coar:.3f}, S02 {r.steps})"
        )
    result = CalibrationResult(
        succeeded=best is not None,
        scene=best_scene,
        evaluation=best_eval,
        best=best,
        rows=tuple(rows),
        design=lengths,
        source=name,
        message=message,
    )
    if out_path is not None:
        report = result.report()
        if best_scene is not None:
            header = "".join(f"# {line}\n" for line in (f"calibrated from {name!r}", message))
            write_scene(best_scene, out_path, header=header)
        atomic_write_text(f"{out_path}.report.txt", report)
    return result
