"""The ``report`` command of ``armbox``: a search's report as one HTML file to open in a browser.

``armbox report DB [--run R] [--top K] [--out FILE] [--weights ...] [--scene FILE]`` writes
the page :mod:`agents.report` builds (default ``<db stem>-<scene file stem>-run<R>-report.html``
beside the database) and prints its path. The database is only read.
"""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.args import CliError, one_line, positive_int, weights_arg
from agents.cli.design import WEIGHTS_HELP
from agents.cli.outputs import check_out, scene_stem
from agents.report import DEFAULT_TOP, ReportError, load_run, report_path, write_report

__all__ = ["add_commands", "cmd_report"]


def cmd_report(args: argparse.Namespace) -> int:
    """Write the report of a stored search run and print where it is."""
    try:
        result, scene, run = load_run(args.db, args.run, args.scene)
    except ReportError as exc:
        raise CliError(str(exc)) from None
    flag = "--out" if args.out else "the report's default path (beside DB; --out picks another)"
    default = report_path(args.db, scene_stem(scene), result.run_id)
    out = check_out(args.out or default, args.db, scene.path, flag=flag)
    try:
        write_report(out, result, scene, top=args.top, weights=args.weights, run=run)
    except ValueError as exc:
        raise CliError(one_line(exc)) from None
    except OSError as exc:
        raise CliError(f"cannot write {out}: {one_line(exc)}") from None
    size = out.stat().st_size / 1e6
    ok = len(result.successes())
    print(f"report: {out} ({size:.1f} MB; run {result.run_id}, {ok} successful designs)")
    return 0


def add_commands(sub: Any) -> None:
    """Add the ``report`` command to the ``armbox`` subparsers."""
    s = sub.add_parser("report", help="write a search's report to open in a browser (HTML)")
    s.add_argument("db", metavar="DB", help="results database")
    s.add_argument("--run", metavar="R", type=positive_int, help="run id (default: the latest)")
    s.add_argument(
        "--top",
        metavar="K",
        type=positive_int,
        default=DEFAULT_TOP,
        help=f"record the trajectories of the best K designs by P (default {DEFAULT_TOP})",
    )
    s.add_argument(
        "--out",
        metavar="FILE",
        help="HTML file to write (default DB-STEM-SCENE-FILE-STEM-runR-report.html beside DB)",
    )
    s.add_argument(
        "--weights", type=weights_arg, help=f"the weights the page starts with: {WEIGHTS_HELP}"
    )
    s.add_argument(
        "--scene", metavar="FILE", help="the run's scene file, if it is not a shipped scene"
    )
    s.set_defaults(func=cmd_report)
