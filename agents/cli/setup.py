"""``armbox setup`` and ``armbox calibrate``: set up a new enclosure, by search or by a grid.

``armbox calibrate`` is set-up's grid strategy (:mod:`agents.setup.calibrate`): the fields
alone, for the scene's start pose and route, and no extra needed; it prints the call it runs.
The rest of this docstring is ``armbox setup``'s.


Writes ``--out`` (default ``<scene file stem>-setup.toml`` in the current folder; never a name
taken from the file's contents; on a rerun ``-setup-2.toml`` and so on, so the previous
outputs are kept), ``OUT.report.txt`` (everything tried, and the diagnosis when nothing worked)
and ``OUT.png`` (the best attempt's test trajectory, titled with the set-up's real outcome;
the ``render`` extra).

When the scene's design and base cannot be set up, the changes of
:mod:`agents.setup.fallback` are tried (``--no-fallback``: not), and the first that works is
written, the changed design or base named in the file's header and the output. When nothing
works, the best attempt is written anyway, by default, marked ``setup_status = "unsolved:
<reason>"`` (:mod:`armbox_gym.scene.setup_keys`): a failed set-up is not a dead end, ``armbox
search`` runs on it and warns in one line. It is the default rather than behind a flag
because the file says what it is (no command mistakes it for a solved set-up) and the
exit status still says "not solved".

Exit status 0 when solved, 1 when not (the best attempt written, with a one-line warning; or,
when no trial had a clear start pose, nothing written and one ``armbox: error:`` line), 2 for a
usage error. Lengths in cm.
"""

from __future__ import annotations

import argparse
import inspect
import math
import sqlite3
import sys
from pathlib import Path
from typing import Any

from agents.cli.args import (
    DESIGN_FORMAT,
    CliError,
    check_design,
    design_arg,
    load_scene_arg,
    nonnegative_int,
    one_line,
    positive_int,
)
from agents.cli.outputs import check_out, scene_stem
from agents.setup import SetupError, SetupSettings
from agents.setup.calibrate import calibrate
from agents.setup.diagnosis import diagnose, draw_best, recorded_best, report
from agents.setup.fallback import FallbackResult, setup_with_fallback
from agents.setup.run import SetupResult, TrialRecord
from agents.setup.warmup import announce_warm_up
from agents.store import sqlite_problem
from armbox_gym.core.files import atomic_write_text
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import write_scene

__all__ = ["add_commands", "cmd_calibrate", "cmd_setup"]


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 s, got {text}")
    return v


def _margin_cm(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a clearance in cm, got {text!r}") from None
    if not (v >= 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a finite clearance >= 0 cm, got {text}")
    return v


def _outputs(out: Path, explicit: bool) -> Path:
    """The scene file to write: ``out``, or on a rerun the first free ``STEM-N.toml``.

    A rerun keeps the previous outputs (scene, report, picture): the default name gets the
    first number (2, 3, ...) for which none of the three exists. An explicit ``--out`` is
    the user's choice and is overwritten.
    """
    if explicit:
        return out

    def taken(p: Path) -> bool:
        return any(Path(f"{p}{ext}").exists() for ext in ("", ".report.txt", ".png"))

    k, path = 2, out
    while taken(path):
        path = out.with_name(f"{out.stem}-{k}{out.suffix}")
        k += 1
    return path


def cmd_setup(args: argparse.Namespace) -> int:
    """Run the set-up search on a scene; write the scene, its report and its picture."""
    scene = load_scene_arg(args.scene, check_start=args.keep_pose, warn_unsolved=False)
    given = check_out(args.out or f"{scene_stem(scene)}-setup.toml", scene.path, args.db)
    out = _outputs(given, explicit=args.out is not None)
    for extra in (f"{out}.report.txt", f"{out}.png"):
        check_out(extra, scene.path, args.db)
    if args.resume and args.db is None:
        raise CliError("--resume needs the --db file the set-up was stored in")
    if args.db is not None:
        check_out(args.db, scene.path, flag="--db")
    budget = args.budget if args.budget is not None else (None if args.time else 300)
    primitives = tuple(args.primitives.split(",")) if args.primitives else None
    settings = SetupSettings(
        budget=budget,
        time_limit=args.time,
        seed=args.seed,
        fields=args.fields,
        pose="scene" if args.keep_pose else "search",
        route=args.route,
        stop_when_solved=args.stop_when_solved,
        patience=args.patience,
        primitives=primitives,
        plan=not args.no_plan,
        plan_time=args.plan_time,
        plan_margin=args.plan_margin,
        self_avoidance=args.self_avoidance,
        avoid_points=args.avoid_points,
    )
    if not args.quiet:  # numba's first compile, said and timed before the --time clock
        announce_warm_up(scene, settings.threads, plan=settings.plan)
    bar = _bar(budget, quiet=args.quiet)
    try:
        found = setup_with_fallback(
            scene,
            args.design,
            settings,
            storage=args.db,
            resume=args.resume,
            callback=bar.update if bar is not None else None,
            fallback=not args.no_fallback,
        )
    except (SetupError, SceneError) as exc:
        raise CliError(one_line(exc)) from None
    except Exception as exc:
        problem = _storage_problem(args.db, exc)
        if problem is None:
            raise
        raise CliError(problem) from None
    finally:
        if bar is not None:
            bar.close()
    result = found.result
    tried = tuple(found.tried())
    if result is None:  # not one attempt ran the controller: nothing to write
        text = "; ".join(" ".join(t.split()) for t in tried)
        raise CliError(f"no design or base could be set up: {text}")
    return _write(result, found, tried, out)


def _write(result: SetupResult, found: FallbackResult, tried: tuple[str, ...], out: Path) -> int:
    """Write the report, the scene (solved, or the best attempt marked unsolved), the picture."""
    change = found.change
    assert change is not None
    text = report(result)
    diagnosis = None if result.solved else diagnose(result, tried=tried)
    if diagnosis is not None:
        text += "\ndiagnosis\n" + diagnosis.text() + "\n"
    elif len(tried) > 1:
        text += "\ntried:\n" + "".join(f"  - {t}\n" for t in tried)
    report_path = Path(f"{out}.report.txt")
    picture = Path(f"{out}.png")
    status = "" if result.solved else unsolved_status(result)
    writable = result.solved or result.best_trial.state == "evaluated"
    try:
        atomic_write_text(report_path, text)
        if writable:
            lines = [f"set up from {result.source!r} by armbox setup", _first(text)]
            if change.changed:
                lines.append(f"CHANGED: {change.label} (the scene's own could not be set up)")
            if status:
                lines.append(f"{status}: the best attempt, for armbox search to run on")
            scene = result.scene.replace(setup_status=status) if status else result.scene
            write_scene(scene, out, header="".join(f"# {line}\n" for line in lines))
    except OSError as exc:
        raise CliError(f"cannot write {out} or {report_path}: {one_line(exc)}") from None
    try:
        drawn = _draw(result, picture)
    except OSError as exc:
        raise CliError(f"cannot write {picture}: {one_line(exc)}") from None
    print(report(result, top=10), end="")
    if diagnosis is not None:
        print("\ndiagnosis\n" + diagnosis.text())
    elif len(tried) > 1:
        print("\ntried:\n" + "\n".join(f"  - {t}" for t in tried))
    print(f"report: {report_path}" + (f"\npicture: {picture}" if drawn else ""))
    if result.solved:
        if change.changed:
            print(f"CHANGED: {change.label}; the scene's own design and base could not be set up")
        print(f"scene: {out}  (next: armbox search {out})")
        return 0
    if not writable:
        print(
            f"armbox: error: no start pose of any trial was clear of the walls, so {out} was "
            f"not written; the diagnosis is above and in {report_path}",
            file=sys.stderr,
        )
        return 1
    print(f"scene: {out}  (unsolved; armbox search {out} runs on it)")
    print(
        f"armbox: warning: no setting made the design succeed robustly; wrote the best attempt "
        f'to {out} marked setup_status = "unsolved" (the diagnosis is in {report_path})',
        file=sys.stderr,
    )
    return 1


def unsolved_status(result: SetupResult) -> str:
    """The ``setup_status`` of an unsolved set-up: ``unsolved: <the best attempt's end>``."""
    best = result.best_trial
    ended = best.outcome or best.state
    if ended == "success":
        ended = "success from its nominal start, not robust"
    return (
        f"unsolved: no setting of {len(result.trials)} trials succeeded robustly; best trial "
        f"{best.number}: {ended} at {best.progress:.0%} of the test trajectory"
    )


def _storage_problem(db: str | None, exc: BaseException) -> str | None:
    """One line for an error of the set-up's Optuna storage (a full disk, a corrupt file).

    None if ``exc`` is not one (a bug, to show as it is).
    """
    orig = getattr(exc, "orig", None)  # sqlalchemy's DBAPIError wraps sqlite3's error
    if isinstance(orig, sqlite3.Error):
        exc = orig
    if isinstance(exc, sqlite3.Error):
        return sqlite_problem(db or "the set-up's database", "use", exc)
    if isinstance(exc, OSError):
        where = db if db is not None else "the set-up's files"
        return f"cannot write {where}: {one_line(exc)}"
    if type(exc).__module__.startswith("sqlalchemy"):
        return f"the set-up database {db}: {one_line(exc)[:300]}"
    return None


def _first(text: str) -> str:
    return text.splitlines()[1] if len(text.splitlines()) > 1 else ""


def _draw(result: Any, picture: Path) -> bool:
    try:
        draw_best(result, picture, recorded_best(result))
    except ImportError:
        print("(no picture: the render extra is not installed)", file=sys.stderr)
        return False
    return True


class _Bar:
    """A tqdm bar of trials with the best so far."""

    def __init__(self, total: int | None) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(total=total, unit="trial", desc="setup", dynamic_ncols=True)

    def update(self, record: TrialRecord, best: TrialRecord, done: int) -> None:
        self.bar.n = done
        state = "solved" if best.solved else (best.outcome or best.state)
        self.bar.set_postfix_str(
            f"best #{best.number} {state} score {best.score:.3f} ({best.progress:.0%})",
            refresh=False,
        )
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Search field settings for a design; write a tuned copy of the scene and its report.

    ``armbox calibrate`` is an alias of set-up's grid strategy
    (:func:`agents.setup.calibrate.calibrate`): its first line of output is the call it runs.

    The report (everything tried, the outcome counts and where the failing settings failed) is
    printed and saved beside the scene as ``OUT.report.txt``. When no setting makes the design
    succeed, ``OUT`` is not written, one ``armbox: error:`` line on stderr says so and names
    the report, and the exit status is 1.
    """
    scene = load_scene_arg(args.scene)
    design = check_design(scene, args.design)
    out = check_out(args.out or f"{scene_stem(scene)}-calibrated.toml", scene.path)
    report = check_out(f"{out}.report.txt", scene.path)
    existed = out.exists()
    grids = {k: getattr(args, k) for k in ("strengths", "thicknesses", "angles", "exponents")}
    # an alias of set-up's grid strategy: say what it runs, as a call one could type
    shown = ", ".join(f"{k}={v!r}" for k, v in grids.items())
    print(
        f"runs agents.setup.calibrate.calibrate({scene.name!r}, design={list(design)!r}, "
        f"{shown}, out={str(out)!r}): set-up by a grid of field settings (start pose and route "
        f"kept; `armbox setup` searches those too)"
    )
    try:
        result = calibrate(
            scene,
            design,
            strengths=args.strengths,
            thicknesses=args.thicknesses,
            angles=args.angles,
            exponents=args.exponents,
            out=out,
            progress=args.progress,
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"cannot write {out} or {report}: {one_line(exc)}") from None
    print(result.report(), end="")
    if result.succeeded:
        print(f"scene: {out}\nreport: {report}")
        return 0
    kept = " (the file already there is unchanged)" if existed else ""
    print(
        f"armbox: error: no field setting made the design succeed, so {out} was not "
        f"written{kept}; the report is in {report}",
        file=sys.stderr,
    )
    return 1


def _calibrate_default(name: str) -> list[float] | None:
    """The default of one of :func:`~agents.setup.calibrate.calibrate`'s grids (one place)."""
    value = inspect.signature(calibrate).parameters[name].default
    return None if value is None else [float(v) for v in value]


def _grid_help(name: str, what: str) -> str:
    default = _calibrate_default(name)
    shown = "the scene's own" if default is None else " ".join(f"{v:g}" for v in default)
    return f"{what} to try (default: {shown})"


def _bar(total: int | None, *, quiet: bool) -> _Bar | None:
    return None if quiet else _Bar(total)


def add_commands(sub: Any) -> None:
    """Add ``setup`` and ``calibrate`` to the ``armbox`` subparsers."""
    defaults = SetupSettings()
    s = sub.add_parser(
        "setup",
        help="find the start pose, fields and route of a new enclosure (exit 1 if none works)",
    )
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=design_arg, help=f"the design to set up: {DESIGN_FORMAT}")
    size = s.add_mutually_exclusive_group()
    size.add_argument(
        "--budget", type=positive_int, help=f"trials (default {defaults.budget}; >= 1)"
    )
    size.add_argument("--time", type=_positive_float, help="seconds to search instead")
    s.add_argument(
        "--out",
        help="scene file to write (default SCENE-FILE-STEM-setup.toml here, or -setup-2.toml "
        "and so on when a previous run's outputs exist; an explicit --out is overwritten)",
    )
    s.add_argument("--db", help="SQLite file of the Optuna study (resumable)")
    s.add_argument("--resume", action="store_true", help="continue the set-up stored in --db")
    s.add_argument(
        "--seed", type=nonnegative_int, default=defaults.seed, help="the sampler's seed (>= 0)"
    )
    s.add_argument(
        "--fields",
        choices=("global", "per_primitive", "scene"),
        default=defaults.fields,
        help="one t, V, E for all primitives (angles per primitive), a strength per "
        "primitive too, or the scene's own fields",
    )
    s.add_argument(
        "--route",
        choices=("auto", "scene", "planned", "plan"),
        default=defaults.route,
        help="the scene's poles, a planned route, the motion plan's poles (plan; its start "
        "pose then a choice too), or auto: the plan's when the planner finds a path kept "
        "--plan-margin off the walls, else the scene's or a planned route",
    )
    s.add_argument(
        "--self-avoidance",
        choices=("auto", "search", "on", "off"),
        default=defaults.self_avoidance,
        help="the controller's self-avoidance, beyond the paper (scene key self_avoidance: "
        "non-neighbour links pushed apart): searched on or off (search; auto: where the scene "
        "ends a run on self-collision), always on with its field searched (on), or the scene's "
        "(off)",
    )
    s.add_argument(
        "--avoid-points",
        choices=("auto", "search", "off"),
        default=defaults.avoid_points,
        help="the controller's obstacle-avoidance points, beyond the paper (scene key "
        "avoid_points): the scene's, then joint 2 and every link's midpoint for the rest of "
        "the search if no trial of its first quarter succeeded and a third of its wall "
        "contacts are links', not joints' (auto, the default); each trial chooses the "
        "paper's (joints 3 on), joint 2 too, or joint 2 and every link's midpoint (search); "
        "or the scene's kept (off)",
    )
    s.add_argument(
        "--plan-time",
        type=_positive_float,
        help="seconds for the motion planner before the search (default min(10, a third of "
        "--time); with --budget, 20,000 samples); its path gives a start pose and poles to "
        "search (the plan extra)",
    )
    s.add_argument(
        "--plan-margin",
        type=_margin_cm,
        default=defaults.plan_margin,
        help=f"cm the planned path keeps off the walls beyond the evaluator's rules, so the "
        f"controller can follow its poles (default {defaults.plan_margin:g}; at most a quarter "
        "of the gate's free width when more leaves only its centre line; none found: the plain "
        "plan, whose poles auto does not take)",
    )
    s.add_argument(
        "--no-plan", action="store_true", help="no motion planner: search as without a plan"
    )
    s.add_argument(
        "--no-fallback",
        action="store_true",
        help="set up only the given design and base (by default, when they cannot be set up, "
        "a shorter link 1 where it cannot swing into the opening, longer links, one link "
        "more and bases within the scene's base_region are tried, "
        "each proven by the planner, with a share of the budget)",
    )
    s.add_argument("--primitives", help="comma-separated names: search only their fields")
    s.add_argument("--keep-pose", action="store_true", help="keep the scene's start pose")
    s.add_argument("--stop-when-solved", action="store_true", help="stop at the first solved trial")
    s.add_argument(
        "--patience",
        type=positive_int,
        default=300,
        help="once solved, stop after N trials without a better one (default 300)",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_setup)

    s = sub.add_parser(
        "calibrate",
        help="tune the repelling fields for the initial design (exit 1 if no setting works)",
    )
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=design_arg, help=f"design to calibrate for: {DESIGN_FORMAT}")
    s.add_argument(
        "--out",
        help="scene file to write, never the input file (default SCENE-FILE-STEM-calibrated.toml)",
    )
    for flag, what in (
        ("strengths", "field strengths V_j (>= 0)"),
        ("thicknesses", "field thicknesses, cm (> 0)"),
        ("angles", "repelling angles, deg (-90, -45, 0, 45, 90)"),
        ("exponents", "field exponents E (> 0)"),
    ):
        s.add_argument(
            f"--{flag}",
            type=float,
            nargs="+",
            default=_calibrate_default(flag),
            help=_grid_help(flag, what),
        )
    shown = s.add_mutually_exclusive_group()
    shown.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=True,
        help="print each grid point's result to stderr (the default)",
    )
    shown.add_argument("--quiet", dest="progress", action="store_false", help="no progress")
    s.set_defaults(func=cmd_calibrate)
