"""The ``armbox`` command line: scenes, designs, searches, calibration, and RL agents.

One argument parser for every command: :mod:`agents.cli.design` (scenes, show, search,
select, export, calibrate), :mod:`agents.cli.report` (report, the HTML page of a search),
:mod:`agents.cli.rl` (train, evaluate; the ``rl`` extra) and :mod:`agents.cli.setup` (setup;
the ``setup`` extra). The library never imports this package.

Every error a user can cause (unknown scene, malformed design, bad weights, missing database,
nothing to resume, bad agent config, missing extra) prints one clear line on stderr and exits
with status 2; an interrupted search exits 130; ``calibrate`` and ``setup`` exit 1, with one
``armbox: error:`` line naming the report, when no setting makes the design succeed.
Output piped into a reader that stops early (``armbox scenes | head -1``) ends the command
quietly with status 141 (128 + SIGPIPE, what the shell reports for a program killed by a
closed pipe), with no traceback. Torch and SB3 are imported only by ``train`` and
``evaluate``.
"""

from __future__ import annotations

import argparse
import os
import select
import sys
from collections.abc import Sequence

from agents.cli import design, drawing, generate, plan, report, rl, setup
from agents.cli.args import CliError, Parser
from agents.cli.design import DEFAULT_DB

__all__ = ["DEFAULT_DB", "EXIT_BROKEN_PIPE", "CliError", "build_parser", "main"]

EXIT_BROKEN_PIPE = 141
"""Exit status when stdout's reader went away (128 + SIGPIPE, as the shell reports it)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``armbox``."""
    p = Parser(
        prog="armbox",
        description="Rapid-prototype redundant planar arms for enclosed spaces (cm, rad).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    design.add_commands(sub)
    report.add_commands(sub)
    rl.add_commands(sub)
    setup.add_commands(sub)
    generate.add_commands(sub)
    drawing.add_commands(sub)
    plan.add_commands(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armbox`` console script."""
    parser = build_parser()
    args = None
    try:
        args = parser.parse_args(argv)
        if getattr(args, "backend", None) == "local":
            args.backend = "process" if args.workers > 1 else "serial"
        code = int(args.func(args))
        sys.stdout.flush()  # inside the try: a closed pipe fails here, not at interpreter exit
        return code
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise  # a broken pipe of something else (a worker process): not ours to hide
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except CliError as exc:
        print(f"armbox: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"armbox: interrupted{_resume_hint(args)}", file=sys.stderr)
        return 130


def _resume_hint(args: argparse.Namespace | None) -> str:
    """How to continue an interrupted command, if it stored anything to continue from."""
    command = getattr(args, "command", None)
    if command == "search":
        return "; rerun with --resume to continue"
    if command == "setup":
        if getattr(args, "db", None):
            return f"; rerun with --resume --db {args.db} to continue"  # type: ignore[union-attr]
        return "; nothing was stored (a set-up given --db FILE can be resumed)"
    return ""


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose reading end was closed (poll reports an error on it)."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):
        return False
    if not hasattr(select, "poll"):  # pragma: no cover - Windows: trust the exception
        return True
    poller = select.poll()
    poller.register(fd, select.POLLOUT)
    return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))


def _silence_stdout() -> None:
    """Point stdout at devnull after its reader closed the pipe (Python docs, "Note on SIGPIPE").

    Python flushes stdout again at exit; with the pipe closed that flush would print
    ``Exception ignored ... BrokenPipeError``, so stdout's file descriptor is replaced.
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # pragma: no cover - stdout without a file descriptor
        pass
