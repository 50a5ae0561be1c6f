"""The ``armbox`` command line: scenes, designs, searches, calibration, and RL agents.

One argument parser for every command: :mod:`agents.cli.design` (scenes, show, search,
select, export, calibrate) and :mod:`agents.cli.rl` (train, evaluate; the ``rl`` extra).
The library never imports this package.

Every error a user can cause (unknown scene, malformed design, bad weights, missing database,
bad agent config, missing extra) prints one clear line on stderr and exits with status 2; an
interrupted search exits 130; ``calibrate`` exits 1 when no field setting makes the design
succeed. Torch and SB3 are imported only by ``train`` and ``evaluate``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from agents.cli import design, rl
from agents.cli.args import CliError, Parser
from agents.cli.design import DEFAULT_DB

__all__ = ["DEFAULT_DB", "CliError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``armbox``."""
    p = Parser(
        prog="armbox",
        description="Rapid-prototype redundant planar arms for enclosed spaces (cm, rad).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    design.add_commands(sub)
    rl.add_commands(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armbox`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "backend", None) == "local":
            args.backend = "process" if args.workers > 1 else "serial"
        return int(args.func(args))
    except CliError as exc:
        print(f"armbox: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("armbox: interrupted; rerun with --resume to continue", file=sys.stderr)
        return 130
