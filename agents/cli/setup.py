"""``armbox setup``: find the start pose, the fields and the route of a new enclosure.

Writes ``--out`` (default ``<scene file stem>-setup.toml`` in the current folder; never a name
taken from the file's contents): the set-up scene (only when solved),
``OUT.report.txt`` (everything tried, and the diagnosis when nothing worked) and ``OUT.png``
(the best attempt's test trajectory; the ``render`` extra). Exit status 0 when solved, 1 with
one ``armbox: error:`` line when no setting worked (the diagnosis printed above it), 2 for a
usage error. Lengths in cm.
"""

from __future__ import annotations

import argparse
import sqlite3
import sys
from pathlib import Path
from typing import Any

from agents.cli.args import (
    DESIGN_FORMAT,
    CliError,
    design_arg,
    load_scene_arg,
    nonnegative_int,
    one_line,
    positive_int,
)
from agents.cli.outputs import check_out, scene_stem
from agents.setup import SetupError, SetupSettings, setup_scene
from agents.setup.diagnosis import diagnose, draw_best, recorded_best, report
from agents.setup.run import TrialRecord
from agents.store import sqlite_problem
from armbox_gym.core.files import atomic_write_text
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import write_scene

__all__ = ["add_commands", "cmd_setup"]


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 s, got {text}")
    return v


def cmd_setup(args: argparse.Namespace) -> int:
    """Run the set-up search on a scene; write the scene, its report and its picture."""
    scene = load_scene_arg(args.scene, check_start=args.keep_pose)
    out = check_out(args.out or f"{scene_stem(scene)}-setup.toml", scene.path, args.db)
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
        self_avoidance=args.self_avoidance,
        avoid_points=args.avoid_points,
    )
    bar = _bar(budget, quiet=args.quiet)
    try:
        result = setup_scene(
            scene,
            args.design,
            settings,
            storage=args.db,
            resume=args.resume,
            callback=bar.update if bar is not None else None,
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
    text = report(result)
    diagnosis = None if result.solved else diagnose(result)
    if diagnosis is not None:
        text += "\ndiagnosis\n" + diagnosis.text() + "\n"
    report_path = Path(f"{out}.report.txt")
    picture = Path(f"{out}.png")
    try:
        atomic_write_text(report_path, text)
        if result.solved:
            header = "".join(
                f"# {line}\n"
                for line in (f"set up from {result.source!r} by armbox setup", _first(text))
            )
            write_scene(result.scene, out, header=header)
    except OSError as exc:
        raise CliError(f"cannot write {out} or {report_path}: {one_line(exc)}") from None
    try:
        drawn = _draw(result, picture)
    except OSError as exc:
        raise CliError(f"cannot write {picture}: {one_line(exc)}") from None
    print(report(result, top=10), end="")
    if diagnosis is not None:
        print("\ndiagnosis\n" + diagnosis.text())
    print(f"report: {report_path}" + (f"\npicture: {picture}" if drawn else ""))
    if result.solved:
        print(f"scene: {out}  (next: armbox search {out})")
        return 0
    print(
        f"armbox: error: no setting made the design succeed robustly, so {out} was not "
        f"written; the diagnosis is above and in {report_path}",
        file=sys.stderr,
    )
    return 1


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


def _bar(total: int | None, *, quiet: bool) -> _Bar | None:
    return None if quiet else _Bar(total)


def add_commands(sub: Any) -> None:
    """Add ``setup`` to the ``armbox`` subparsers."""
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
    s.add_argument("--out", help="scene file to write (default SCENE-FILE-STEM-setup.toml, here)")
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
        help="the scene's poles, a planned route, either (auto), or the motion plan's poles "
        "(plan; its start pose then a choice too)",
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
        choices=("search", "off"),
        default=defaults.avoid_points,
        help="the controller's obstacle-avoidance points, beyond the paper (scene key "
        "avoid_points): each trial chooses the paper's (joints 3 on), joint 2 too, or joint 2 "
        "and every link's midpoint (search), or the scene's are kept (off, the default)",
    )
    s.add_argument(
        "--plan-time",
        type=_positive_float,
        help="seconds for the motion planner before the search (default min(10, a third of "
        "--time); with --budget, 20,000 samples); its path gives a start pose and poles to "
        "search (the plan extra)",
    )
    s.add_argument(
        "--no-plan", action="store_true", help="no motion planner: search as without a plan"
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
