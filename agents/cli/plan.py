"""``armbox plan``: a motion planner's verdict on a design in a scene (the ``plan`` extra).

Prints the verdict (path found, its length and least clearance; "no path found in N s / M
samples"; or "impossible: <proof>"), writes the path as CSV (:mod:`agents.plan.output`: step,
angles in rad, end effector in cm, phase marks) and draws it as a PNG beside it (the
``render`` extra). Output names come from the input file's stem (``SCENE-plan.csv``, never
from the scene's ``name``), or ``--out``. Exit status 0 when a path was found, 1 when not
(the verdict says why), 2 for a usage error. Lengths in cm.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from agents.cli.args import (
    DESIGN_FORMAT,
    CliError,
    design_arg,
    load_scene_arg,
    one_line,
    positive_int,
)

__all__ = ["add_commands", "cmd_plan"]


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not 0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"must be > 0 s, got {text}")
    return v


def _stem(scene_arg: str) -> str:
    """The output names' stem: the scene file's stem (a shipped scene's name is its stem)."""
    return Path(scene_arg).stem or "scene"


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan, print the verdict, write the path's CSV and picture."""
    try:
        from agents.plan import plan
        from agents.plan.output import draw_plan, write_path_csv
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise CliError(one_line(exc)) from None
    scene = load_scene_arg(args.scene, check_start=False)
    out = Path(args.out) if args.out else Path(f"{_stem(args.scene)}-plan.csv")
    if out.suffix.lower() != ".csv":
        raise CliError(f"--out: the path is written as CSV; give a .csv file, got {out}")
    if not out.parent.is_dir():
        raise CliError(f"--out: folder {out.parent} does not exist")
    if scene.path is not None and out.resolve() == Path(scene.path).resolve():
        raise CliError(f"--out: refusing to overwrite the input scene file {scene.path}")
    design = args.design if args.design is not None else tuple(scene.initial_design)
    try:
        result = plan(
            scene, design, time_limit=args.time, seed=args.seed, planner=args.planner,
            max_samples=args.samples, self_collision=not args.no_self_collision,
        )  # fmt: skip
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise CliError(one_line(exc)) from None
    except ValueError as exc:
        raise CliError(one_line(exc)) from None
    print(f"{scene.name}: design {','.join(f'{v:g}' for v in design)} cm")
    print(result.verdict)
    picture = out.with_suffix(".png")
    try:
        if result.found:
            write_path_csv(scene, design, result, out)
            print(f"path: {out}  (step, theta_i in rad, end effector in cm, marks t0 t1 t2)")
        draw_plan(scene, design, result, picture)
        print(f"picture: {picture}")
    except ImportError:
        print("(no picture: the render extra is not installed)", file=sys.stderr)
    except OSError as exc:
        raise CliError(f"cannot write {out} or {picture}: {one_line(exc)}") from None
    return 0 if result.found else 1


def add_commands(sub: Any) -> None:
    """Add ``plan`` to the ``armbox`` subparsers."""
    from agents.plan.planner import PLANNERS

    s = sub.add_parser(
        "plan",
        help="a motion planner's verdict: can the design pass the opening and do the task? "
        "(exit 1 if no path was found)",
    )
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=design_arg, help=f"the design to plan: {DESIGN_FORMAT}")
    s.add_argument("--time", type=_seconds, default=10.0, help="seconds to plan (default 10)")
    s.add_argument(
        "--samples", type=positive_int, help="a budget of samples instead (deterministic)"
    )
    s.add_argument("--seed", type=int, default=0, help="the planner's seed (default 0)")
    s.add_argument("--planner", choices=PLANNERS, default="rrtconnect", help="OMPL planner")
    s.add_argument("--no-self-collision", action="store_true", help="let links overlap")
    s.add_argument("--out", help="the path's CSV (default SCENE-plan.csv; the PNG beside it)")
    s.set_defaults(func=cmd_plan)
