"""What every experiment script shares: its command line, its output folder, its records.

Each experiment is ``python -m experiments.<name> [--quick] [--out DIR] [--workers K]``. It
writes to ``experiments/results/<name>/`` (``<name>-quick/`` with ``--quick``, so a quick run
never overwrites the committed full results):

* ``results.md``: the Markdown report, our figures next to the paper's, with its PNGs linked;
* ``config.json``: the resolved settings and seeds, the command line, the package versions and
  the git commit, so anyone can rerun exactly this;
* small PNGs, and whatever machine-readable tables the experiment adds (CSV, JSON).

Large by-products (SQLite stores, models) go in the same folder and are git-ignored.

Units are the library's: centimetres and radians.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import platform
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from armbox_gym.core.metrics import format_measure

RESULTS_DIR = Path(__file__).resolve().parent / "results"
"""Where experiments write by default: ``experiments/results/<name>/``."""

__all__ = [
    "RESULTS_DIR",
    "Output",
    "compact_png",
    "experiment_parser",
    "markdown_table",
    "versions",
]


def experiment_parser(name: str, doc: str | None) -> argparse.ArgumentParser:
    """The argument parser every experiment starts from: ``--quick``, ``--out``, ``--workers``.

    Args:
        name: the experiment's name (its results folder).
        doc: the module docstring; its first line is the description.
    """
    parser = argparse.ArgumentParser(
        prog=f"python -m experiments.{name}",
        description=(doc or name).strip().splitlines()[0],
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a run of seconds with tiny budgets (what the test suite runs); results go to "
        f"experiments/results/{name}-quick/",
    )
    parser.add_argument(
        "--out", default=None, help=f"output folder (default: experiments/results/{name}/)"
    )
    parser.add_argument("--workers", type=int, default=2, help="evaluation processes (default: 2)")
    return parser


def versions() -> dict[str, str]:
    """Python and the versions of the packages an experiment's numbers depend on."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in (
        "armbox",
        "numpy",
        "pymunk",
        "gymnasium",
        "numba",
        "stable-baselines3",
        "sb3-contrib",
        "torch",
    ):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


def _git(*args: str) -> str | None:
    """Output of a git command in this checkout, or None (no git, not a checkout)."""
    try:
        done = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def _git_commit() -> dict[str, Any]:
    """The checkout's commit, and whether tracked files differed from it (a dirty tree)."""
    head = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "git_commit": head.strip() if head else None,
        "git_dirty": None if status is None else bool(status.strip()),
    }


def _plain(value: Any) -> Any:
    """Dataclasses, paths and tuples as JSON-ready values."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value))
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


class Output:
    """An experiment's output folder and its records.

    Args:
        name: the experiment's name.
        out: the folder, or None for ``experiments/results/<name>[-quick]/``.
        quick: whether this is a ``--quick`` run.

    Attributes:
        dir: the folder (created).
        started: ``time.perf_counter()`` at creation, for :meth:`elapsed`.
    """

    def __init__(self, name: str, out: str | Path | None = None, quick: bool = False) -> None:
        self.name = name
        self.quick = quick
        default = RESULTS_DIR / (f"{name}-quick" if quick else name)
        self.dir = Path(out) if out is not None else default
        self.dir.mkdir(parents=True, exist_ok=True)
        self.started = time.perf_counter()

    def path(self, filename: str) -> Path:
        """``dir / filename``."""
        return self.dir / filename

    def elapsed(self) -> float:
        """Seconds since the output was opened."""
        return time.perf_counter() - self.started

    def save_config(
        self,
        settings: Any,
        seeds: Sequence[int] = (),
        argv: Sequence[str] | None = None,
        **extra: Any,
    ) -> Path:
        """Write ``config.json``: settings, seeds, command line, versions, git commit.

        Args:
            settings: the resolved settings (a dataclass or a dict).
            seeds: every seed the run used.
            argv: the arguments the script was given (None: ``sys.argv[1:]``).
            **extra: further JSON-ready entries.
        """
        args = list(sys.argv[1:] if argv is None else argv)
        record = {
            "experiment": self.name,
            "quick": self.quick,
            "settings": _plain(settings),
            "seeds": list(seeds),
            **{k: _plain(v) for k, v in extra.items()},
            "command": " ".join(["python", "-m", f"experiments.{self.name}", *args]),
            "versions": versions(),
            **_git_commit(),
        }
        return self.write_json("config.json", record)

    def write_json(self, filename: str, data: Any) -> Path:
        """Write ``data`` as indented JSON."""
        path = self.path(filename)
        path.write_text(json.dumps(_plain(data), indent=2) + "\n", encoding="utf-8")
        return path

    def write_report(self, title: str, sections: Iterable[str]) -> Path:
        """Write ``results.md``: a title, the sections, and a footer naming the rerun command."""
        flag = " --quick" if self.quick else ""
        footer = (
            f"_Written by `python -m experiments.{self.name}{flag}` in {self.elapsed():.0f} s; "
            "settings, seeds and versions in `config.json`._"
        )
        text = f"# {title}\n\n" + "\n\n".join(s.strip() for s in sections if s) + f"\n\n{footer}\n"
        path = self.path("results.md")
        path.write_text(text, encoding="utf-8")
        return path


def _cell(value: Any, digits: int) -> str:
    """A table cell: floats to ``digits`` decimals, None and NaN as ``-``, others as text."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    return format_measure(value, digits) if value is None or number else str(value)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 2) -> str:
    """A Markdown table; numbers (and None) go through ``format_measure``, the rest ``str``."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(c, digits) for c in row) + " |")
    return "\n".join(lines) + "\n"


def compact_png(*paths: str | Path) -> None:
    """Re-save PNGs with a 256-colour palette (about 3x smaller), so results stay committable."""
    from PIL import Image  # a dependency of matplotlib

    for path in paths:
        with Image.open(path) as image:
            small = image.convert("RGB").quantize(256)
        small.save(path, optimize=True)
