"""The design commands of ``armbox``: scenes, show, search, select, export.

``search`` writes its table (Markdown, CSV), its report (HTML, :mod:`agents.report`) and a
gallery of the best designs beside the results database, named after the database, the scene
file and the run (:mod:`agents.cli.outputs`; never after the ``name`` inside the scene file),
each atomically, after the results are committed and before anything is printed. ``select``
and ``export`` only read the database.

Lengths in cm, R02 in rad, S02 in control steps.
"""

from __future__ import annotations

import argparse
import os
import sys
from datetime import datetime
from pathlib import Path
from typing import Any

from agents.cli.args import (
    DESIGN_FORMAT,
    CliError,
    cap_workers,
    check_design,
    design_arg,
    load_scene_arg,
    one_line,
    positive_int,
    weights_arg,
    with_joint_limits,
)
from agents.cli.arm_export import ARM_FORMATS, add_arm_arguments, arm_export_text
from agents.cli.outputs import check_out, ignore_outputs, run_outputs, scene_stem
from agents.executors import make_backend
from agents.heuristic_search import (
    ALREADY_FINISHED,
    SearchResult,
    SearchSettings,
    heuristic_search,
    load_result,
)
from agents.report import write_report
from agents.search.runs import describe_runs, stored_runs
from agents.search.settings import check_for_design
from agents.store import StoreError
from armbox_gym.core.design_space import format_design, obeys_min_link_length
from armbox_gym.core.files import atomic_write_text
from armbox_gym.core.metrics import format_measure
from armbox_gym.scene.extend import last_link, scene_for_design
from armbox_gym.scene.library import has_start_pose, list_scenes, load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs

__all__ = [
    "DEFAULT_DB",
    "add_commands",
    "cmd_export",
    "cmd_scenes",
    "cmd_search",
    "cmd_select",
    "cmd_show",
]

DEFAULT_DB = "armbox-results.sqlite"
"""The results database ``armbox search`` writes unless ``--db`` is given."""

WEIGHTS_HELP = "eq. (25) weights k >= 0, not all 0, e.g. dof=2,coar=1 (missing ones are 1)"
"""The ``--weights`` help of search, select and export."""

Subparsers = Any
"""argparse's subparsers action (its class is private to argparse)."""


def cmd_scenes(args: argparse.Namespace) -> int:
    """List the shipped scenes with their initial designs."""
    for name in list_scenes():
        s = load_scene(name)
        design = ", ".join(f"{v:g}" for v in s.initial_design)
        print(f"{name:16s} {len(s.initial_design):2d} links ({design}) cm  {s.description}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Evaluate one design and draw it; preview a scene that has no start pose yet."""
    scene = load_scene_arg(args.scene, check_start=False)
    if args.preview or not has_start_pose(scene):
        return _show_preview(scene, args)
    scene = load_scene_arg(args.scene)
    design = check_design(scene, args.design)
    ev = evaluate_design(scene, design, record=True)
    print(
        f"{scene.name} {design}: {ev.outcome} ({ev.message}); S02 {ev.steps}, "
        f"R02 {format_measure(ev.joint_displacement)} rad, COAR02 {format_measure(ev.coar)}, "
        f"w12 {format_measure(ev.manipulability)}, DOF {ev.dof}"
    )
    out = check_out(args.out or f"{scene_stem(scene)}.png", scene.path)
    try:
        from armbox_gym.render import draw_evaluation
    except ImportError as exc:  # pragma: no cover - depends on extras
        raise CliError(str(exc)) from None
    try:
        draw_evaluation(scene, ev, out)
    except OSError as exc:
        raise CliError(f"cannot write {out}: {one_line(exc)}") from None
    print(f"picture: {out}")
    return 0


def _show_preview(scene: Scene, args: argparse.Namespace) -> int:
    """Draw the scene alone (geometry, fields, gate, target, base, poles): no test trajectory."""
    design = check_design(scene, args.design)
    out = check_out(args.out or f"{scene_stem(scene)}.png", scene.path)
    try:
        from armbox_gym.render.preview import draw_preview, preview_caption
    except ImportError as exc:  # pragma: no cover - depends on extras
        raise CliError(str(exc)) from None
    posed = has_start_pose(scene)
    print(preview_caption(scene, design, start_pose=posed))
    if not posed:
        print(f"(next: armbox setup {args.scene} finds a start pose, fields and route)")
    try:
        draw_preview(scene, out, design, start_pose=posed)
    except OSError as exc:
        raise CliError(f"cannot write {out}: {one_line(exc)}") from None
    print(f"picture: {out}")
    return 0


def _warm_up_compiled(scene: Scene) -> None:
    """Load the compiled evaluator's kernels, saying so if numba has to compile them.

    The first run after an install (or a change to the kernels) compiles them, about 10-20 s;
    later runs load numba's on-disk cache in a few hundredths of a second and print nothing.
    """
    import threading

    timer = threading.Timer(
        1.0,
        lambda: print(
            "armbox: compiling the evaluator's numba kernels (first run only, 10-20 s)...",
            file=sys.stderr,
            flush=True,
        ),
    )
    timer.start()
    try:
        evaluate_designs(scene, [tuple(scene.initial_design)], threads=1)
    finally:
        timer.cancel()


def _as_flag(message: str) -> str:
    """A search setting's message naming its command-line flag (``step ...`` -> ``--step ...``)."""
    first = message.split(" ", 1)[0]
    if first in ("step", "min_length"):
        return "--" + first.replace("_", "-") + message[len(first) :]
    return message


def cmd_search(args: argparse.Namespace) -> int:
    """Run (or resume) the heuristic search and print the ranked table."""
    scene = with_joint_limits(load_scene_arg(args.scene), args.joint_limits_deg)
    design = check_design(scene, args.design)
    if args.reduce_link is not None and not 1 <= args.reduce_link <= len(design):
        raise CliError(f"--reduce-link must be 1..{len(design)}, got {args.reduce_link}")
    try:
        settings = SearchSettings(
            step=args.step,
            min_length=args.min_length,
            reduce_link=None if args.reduce_link is None else args.reduce_link - 1,
            budget=args.budget,
            min_link_length=args.min_link_length,
        )
        check_for_design(settings, design)
    except ValueError as exc:
        raise CliError(_as_flag(str(exc))) from None
    if not Path(args.db).parent.is_dir():
        raise CliError(f"--db: folder {Path(args.db).parent} does not exist")
    workers = cap_workers(args.workers) if args.backend == "local" else args.workers
    _check_link_rule(scene, design, settings)
    _announce_run(args.db, scene.name, args.resume)
    try:
        backend = make_backend(args.backend, workers=workers, address=args.address)
        backend.connect()  # a bad Ray address fails here, before a run is stored
    except (ImportError, ValueError, ConnectionError) as exc:
        raise CliError(one_line(exc)) from None
    if not args.quiet:
        _warm_up_compiled(scene)
    try:
        with backend:
            result = heuristic_search(
                scene,
                settings,
                backend=backend,
                store=args.db,
                resume=args.resume,
                progress=not args.quiet,
                initial_design=design,
            )
    except StoreError as exc:
        raise CliError(one_line(exc)) from None
    except OSError as exc:  # the file system under the store (a full disk, a lost folder)
        raise CliError(
            f"cannot write {args.db}: {one_line(exc)}; what was committed before is kept "
            "(--resume continues)"
        ) from None
    if result.stop_reason == ALREADY_FINISHED:
        _say_finished(args.db, result)
        return 0
    ok = len(result.successes())
    # Files first, then stdout: a reader that stops early (`| head -1`) loses nothing.
    written = _write_outputs(scene, result, args) if ok else []
    print(
        f"\n{scene.name}: {len(result.records)} designs tested, {ok} succeeded, "
        f"{len(result.minor_hits())} minor hits ({result.stop_reason}); "
        f"results in run {result.run_id} of {args.db}"
    )
    if result.settings.link_rule > 0.0:
        print(
            f"min_link_length {result.settings.link_rule:g} cm: {len(result.skipped())} designs "
            "skipped (a link neither removed nor that long), not evaluated"
        )
    if ok:
        print(result.to_markdown(weights=args.weights, top=args.top), end="")
        for line in written:
            print(line)
    return 0


def _say_finished(db: str, result: SearchResult) -> None:
    """Say that a resumed run had finished, so nothing was done (nor rewritten)."""
    info = next((r for r in stored_runs(db) if r.id == result.run_id), None)
    when = f" on {_when(info.finished)}" if info is not None and info.finished else ""
    print(
        f"run {result.run_id} ({result.scene}) in {db} already finished{when} with "
        f"{len(result.records):,} designs; nothing to do, nothing rewritten (`armbox select "
        f"{db} --run {result.run_id}` shows it; a --budget above {len(result.records)} "
        "extends a run stopped by its budget)"
    )


def _check_link_rule(scene: Scene, design: tuple[float, ...], settings: SearchSettings) -> None:
    """Refuse an initial design that breaks the ``min_link_length`` rule, in one line.

    Raises:
        CliError: naming the short links and where the rule came from.
    """
    explicit = settings.min_link_length is not None
    rule = settings.link_rule if explicit else scene.hardware.min_link_length
    if obeys_min_link_length(design, rule):
        return
    short = ", ".join(f"{x:g}" for x in design if 0.0 < x < rule)
    source = "--min-link-length" if explicit else f"the scene's min_link_length ({scene.name})"
    raise CliError(
        f"the initial design {format_design(design)} has links of {short} cm, shorter than "
        f"{source} = {rule:g} cm; a link is either removed (0) or at least that long: give "
        "--design with such lengths"
    )


def _announce_run(db: str, scene: str, resume: bool) -> None:
    """Refuse a ``--resume`` with nothing to resume; say so when a search joins other runs.

    Raises:
        CliError: for ``--resume`` without the database or without a run of ``scene`` in it,
            or for a file that is not an armbox results database.
    """
    try:
        runs = stored_runs(db)
    except StoreError as exc:
        raise CliError(one_line(exc)) from None
    if resume:
        if not Path(db).exists():
            raise CliError(
                f"--resume: no results database at {db}; drop --resume to start a new search"
            )
        if not any(r.scene == scene for r in runs):
            raise CliError(
                f"--resume: {db} has no run of scene {scene!r} to resume (it holds "
                f"{describe_runs(runs)}); drop --resume to start a new run"
            )
    elif runs:
        print(
            f"armbox: adding run {max(r.id for r in runs) + 1} to {db}, which already holds "
            f"{describe_runs(runs)}; `armbox select {db} --run N` picks one",
            file=sys.stderr,
        )


def _write_outputs(scene: Scene, result: SearchResult, args: argparse.Namespace) -> list[str]:
    """Table (Markdown, CSV), HTML report and gallery of the best designs beside the database.

    Named after the database, the scene *file* and the run (:func:`run_outputs`), each written
    atomically after the results are committed; the ``.gitignore`` beside the database covers
    them. Returns the lines saying where they are (printed by the caller).

    Raises:
        CliError: if a file cannot be written (a full disk); the results stay in the database.
    """
    paths = run_outputs(args.db, scene_stem(scene), result.run_id)
    lines: list[str] = []
    target = paths["md"]
    try:
        atomic_write_text(paths["md"], result.to_markdown(weights=args.weights))
        target = paths["csv"]
        result.to_csv(paths["csv"], weights=args.weights)
        lines.append(f"table: {paths['md']}, {paths['csv']}")
        target = paths["report"]
        run = next((r for r in stored_runs(args.db) if r.id == result.run_id), None)
        write_report(paths["report"], result, scene, weights=args.weights, run=run)
        lines.append(f"report: {paths['report']}")
        target = paths["gallery"]
        if _draw_gallery(scene, result, args, paths["gallery"]):
            lines.append(f"gallery: {paths['gallery']}")
        target = Path(args.db).with_name(".gitignore")
        ignore_outputs(args.db)
    except OSError as exc:
        raise CliError(
            f"cannot write {target}: {one_line(exc)}; the results are safe in run "
            f"{result.run_id} of {args.db} (`armbox report {args.db} --run {result.run_id}` "
            "writes the report again)"
        ) from None
    return lines


def _draw_gallery(scene: Scene, result: SearchResult, args: argparse.Namespace, out: Path) -> bool:
    """The gallery of the best designs by P (False without the ``render`` extra)."""
    try:
        from armbox_gym.render import draw_gallery
    except ImportError:  # pragma: no cover - depends on extras
        return False
    best = result.ranked(weights=args.weights, top=min(args.top or 8, 8))
    split = last_link(result.initial_design)
    evals = [
        evaluate_design(
            scene_for_design(scene, len(r.record.design), split), r.record.design, record=True
        )
        for r in best
    ]
    draw_gallery(scene, evals, out, scores=[r.score for r in best])
    return True


def _when(iso: str) -> str:
    """A stored ISO 8601 UTC time as ``2024-05-01 10:00 UTC``."""
    try:
        return datetime.fromisoformat(iso).strftime("%Y-%m-%d %H:%M UTC")
    except ValueError:
        return iso


def _took(start: str, end: str) -> str:
    """The time between two stored ISO 8601 times: ``"40 s"``, ``"18 min"``, ``"2 h 5 min"``."""
    try:
        seconds = (datetime.fromisoformat(end) - datetime.fromisoformat(start)).total_seconds()
    except ValueError:
        return "?"
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes = round(seconds / 60)
    return f"{minutes} min" if minutes < 60 else f"{minutes // 60} h {minutes % 60} min"


def _open_result(args: argparse.Namespace) -> tuple[SearchResult, str, str]:
    """The run ``select`` and ``export`` show (``--run`` or the latest), named.

    Returns:
        (the run's result, a line naming it: id, scene, designs, start, duration, and a hint
        naming the other runs in the file, or "" when it holds only this one).
    """
    try:
        runs = stored_runs(args.db) if Path(args.db).exists() else []
        if not runs:
            load_result(args.db)  # says why: no file, an empty file, not ours, no runs
        if args.run is not None and all(r.id != args.run for r in runs):
            raise CliError(f"{args.db} has no run {args.run}; it holds {describe_runs(runs)}")
        result = load_result(args.db, args.run)
    except (StoreError, ValueError, LookupError) as exc:
        raise CliError(one_line(exc)) from None
    info = next(r for r in runs if r.id == result.run_id)
    ended = (
        f"finished in {_took(info.created, info.finished)}"
        if info.finished
        else "not finished (--resume continues it)"
    )
    header = (
        f"run {info.id} · {info.scene} · {len(result.records):,} designs "
        f"({len(result.successes()):,} succeeded) · started {_when(info.created)} · {ended}"
    )
    others = ""
    if len(runs) > 1:
        which = "the latest" if args.run is None else "one"
        others = f"{which} of {describe_runs(runs)}; --run N picks another"
    return result, header, others


def cmd_select(args: argparse.Namespace) -> int:
    """Re-rank a search's successful designs with eq. (25), under a line naming the run."""
    result, header, others = _open_result(args)
    if not result.successes():
        raise CliError(
            f"run {result.run_id} ({result.scene}) in {args.db} has no successful design to "
            "rank" + (f"; it is {others}" if others else "")
        )
    print(header + (f" · {others}" if others else "") + "\n")
    print(result.to_markdown(weights=args.weights, top=args.top), end="")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Write a search's table as Markdown or CSV (stdout or --out); the run is named on stderr.

    The table itself stays clean for files and pipes: the line naming the run goes to stderr
    when the table goes to stdout, and into the ``wrote`` line with ``--out``.
    """
    result, header, others = _open_result(args)
    header += f" · {others}" if others else ""
    if args.format in ARM_FORMATS:
        text = arm_export_text(args, result)
    elif args.format == "md":
        text = result.to_markdown(weights=args.weights, top=args.top)
    else:
        text = result.to_csv(None, weights=args.weights, top=args.top)
    if args.out:
        out = check_out(args.out, args.db)
        try:
            atomic_write_text(out, text)
        except OSError as exc:
            raise CliError(f"cannot write {out}: {one_line(exc)}") from None
        print(f"wrote {args.out}: {header}")
    else:
        print(header, file=sys.stderr)
        sys.stdout.write(text)
    return 0


def add_commands(sub: Subparsers) -> None:
    """Add the design commands to the ``armbox`` subparsers."""
    sub.add_parser("scenes", help="list the shipped scenes").set_defaults(func=cmd_scenes)

    s = sub.add_parser("show", help="evaluate one design and draw its test trajectory")
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=design_arg, help=f"{DESIGN_FORMAT} (default: the scene's)")
    s.add_argument("--out", help="PNG to write (default SCENE-FILE-STEM.png, here)")
    s.add_argument(
        "--preview",
        action="store_true",
        help="draw the scene only, no test trajectory (the default for a file without a "
        "start pose)",
    )
    s.set_defaults(func=cmd_show)

    defaults = SearchSettings()
    s = sub.add_parser("search", help="the paper's heuristic design search")
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument(
        "--design", type=design_arg, help=f"initial design: {DESIGN_FORMAT} (default: the scene's)"
    )
    s.add_argument("--step", type=float, default=defaults.step, help="cm moved per permutation")
    s.add_argument(
        "--min-length", type=float, default=defaults.min_length, help="shortest link, cm (0: DOF)"
    )
    s.add_argument(
        "--min-link-length",
        type=float,
        help="each link either removed (0) or at least this long, cm (default: the scene's "
        "min_link_length, 0 = no rule)",
    )
    s.add_argument(
        "--joint-limits-deg",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="every joint's relative angle within [LOW, HIGH] deg, overriding the scene's "
        "joint_limits_deg (a joint passing it ends the run: joint_limit)",
    )
    s.add_argument("--reduce-link", type=int, help="reduced search: take length from link K")
    s.add_argument("--budget", type=positive_int, help="maximum number of evaluations")
    s.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1)
    s.add_argument("--backend", choices=("local", "ray"), default="local")
    s.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    s.add_argument("--db", default=DEFAULT_DB, help=f"results database (default {DEFAULT_DB})")
    s.add_argument("--resume", action="store_true", help="continue an interrupted search")
    s.add_argument("--weights", type=weights_arg, help=WEIGHTS_HELP)
    s.add_argument("--top", type=positive_int, default=10, help="rows of the summary table")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_search)

    for name, func, helptext in (
        ("select", cmd_select, "re-rank a finished search with eq. (25)"),
        ("export", cmd_export, "export a search's table"),
    ):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("db", help="results database")
        s.add_argument("--run", type=positive_int, help="run id (default: the latest)")
        s.add_argument("--weights", type=weights_arg, help=WEIGHTS_HELP)
        s.add_argument("--top", type=positive_int, help="keep the best K designs")
        if name == "export":
            s.add_argument(
                "--format",
                choices=("md", "csv", *ARM_FORMATS),
                default="md",
                help="md, csv: the search's table; urdf, trajectory (CSV, rad), takeaways: "
                "one design (--design, default the best P)",
            )
            s.add_argument("--out", help="file to write (default stdout)")
            add_arm_arguments(s)
        s.set_defaults(func=func)
