"""What every experiment script shares: its command line, its output folder, its records.

Each experiment is ``python -m experiments.<name> [--quick] [--out DIR] [--workers K]``. It
writes to ``experiments/results/<name>/`` (``<name>-quick/`` with ``--quick``, so a quick run
never overwrites the committed full results):

* ``results.md``: the Markdown report, our figures next to the paper's, with its PNGs linked;
* ``config.json``: the resolved settings and seeds, the command line, the package versions and
  the git commit, so anyone can rerun exactly this;
* small PNGs, and whatever machine-readable tables the experiment adds (CSV, JSON).

Large by-products (SQLite stores, models) go in the same folder and are git-ignored.

Results come from the code. A run other than ``--quick`` refuses a git tree with uncommitted
changes (``--allow-dirty`` overrides it, and ``config.json`` then says ``git_dirty: true``), so
a committed result names the commit that wrote it. ``--record-check`` runs the script's
``--quick`` and stores its JSON outputs in the results folder as ``quick_summary.json``
(committed beside the full results); ``--check`` reruns ``--quick`` in a temporary folder
and compares its JSON outputs with that file, entry by entry (numbers to a relative 1e-9,
entries whose key ends in ``seconds`` skipped), exiting 1 with the differences listed
(:func:`check_experiment`). Every script built on :func:`experiment_parser` has the three
flags.

Units are the library's: centimetres and radians.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from agents.versions import RL, package_versions
from armbox_gym.core.metrics import format_measure

RESULTS_DIR = Path(__file__).resolve().parent / "results"
"""Where experiments write by default: ``experiments/results/<name>/``."""

__all__ = [
    "CHECK_FILE",
    "RESULTS_DIR",
    "DirtyTreeError",
    "ExperimentParser",
    "Output",
    "check_experiment",
    "compact_png",
    "compare_summaries",
    "experiment_parser",
    "markdown_table",
    "versions",
]

CHECK_FILE = "quick_summary.json"
"""The committed record of a script's ``--quick`` outputs, in its results folder."""

VOLATILE = re.compile(r"seconds$|^command$")
"""Keys of entries that vary from run to run, skipped by ``--check``: wall-clock times, and a
recorded command line (it names the temporary ``--out`` folder ``--check`` runs in)."""

SECONDS_IN_TEXT = re.compile(r"\b\d+(?:\.\d+)? s\b")
"""A duration in seconds inside a text (a diagnosis's "in 1.45 s"), masked by ``--check``."""

CHECK_RTOL = 1e-9
"""Relative tolerance of ``--check`` on numbers (the last bits may differ across machines)."""

_CHECK_FLAGS = ("--check", "--record-check")


class DirtyTreeError(RuntimeError):
    """Results were to be written from a git tree with uncommitted changes."""


class ExperimentParser(argparse.ArgumentParser):
    """An experiment's argument parser: ``--check`` and ``--record-check`` run on parsing.

    :meth:`parse_args` returns the arguments of a run; with ``--check`` or ``--record-check``
    it runs :func:`check_experiment` instead and exits with its status. A run that is not
    ``--quick`` from a dirty tree is a usage error unless ``--allow-dirty``.
    """

    def __init__(self, experiment: str, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.experiment = experiment

    def parse_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> argparse.Namespace:
        """Parse ``args``; run the check (and exit) for ``--check`` / ``--record-check``."""
        argv = list(sys.argv[1:] if args is None else args)
        parsed = super().parse_args(argv, namespace)
        if parsed.check or parsed.record_check:
            if parsed.check and parsed.record_check:
                self.error("--check and --record-check exclude each other")
            rest = [a for a in argv if a not in _CHECK_FLAGS]
            try:
                status = check_experiment(
                    self.experiment,
                    rest,
                    record=parsed.record_check,
                    allow_dirty=parsed.allow_dirty,
                )
            except DirtyTreeError as exc:
                self.error(str(exc))
            raise SystemExit(status)
        if not parsed.quick and not parsed.allow_dirty:
            problem = dirty_tree_problem()
            if problem is not None:
                self.error(problem)
        return parsed


def experiment_parser(name: str, doc: str | None) -> argparse.ArgumentParser:
    """The argument parser every experiment starts from: ``--quick``, ``--out``, ``--workers``.

    Args:
        name: the experiment's name (its results folder).
        doc: the module docstring; its first line is the description.
    """
    parser = ExperimentParser(
        name,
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
    parser.add_argument(
        "--allow-dirty",
        action="store_true",
        help="run although the git tree has uncommitted changes (config.json says so)",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help=f"rerun --quick in a temporary folder and compare its JSON outputs with the "
        f"results folder's {CHECK_FILE}; exit 1 if they differ",
    )
    parser.add_argument(
        "--record-check",
        action="store_true",
        help=f"run --quick and record its JSON outputs as the results folder's {CHECK_FILE}",
    )
    return parser


def versions() -> dict[str, str]:
    """Python and the versions of the packages an experiment's numbers depend on."""
    return package_versions(("armbox", "numpy", "pymunk", "gymnasium", "numba", *RL))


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


def dirty_tree_problem() -> str | None:
    """Why results may not be written from this checkout now, or None (a clean tree).

    Dirty: tracked files differ from the commit (untracked files do not count). Outside a git
    checkout (an installed copy) there is nothing to refuse.
    """
    status = _git("status", "--porcelain", "--untracked-files=no")
    if status is None or not status.strip():
        return None
    changed = [line[3:] for line in status.splitlines() if line.strip()]
    shown = ", ".join(changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
    return (
        f"the git tree has uncommitted changes ({shown}): results must come from a commit; "
        f"commit or stash them, or pass --allow-dirty (config.json then says git_dirty: true)"
    )


def compare_summaries(got: Any, want: Any, where: str = "") -> list[str]:
    """The differences between two JSON values, one line each (empty: equal).

    Numbers are equal within :data:`CHECK_RTOL` (relative), ``bool`` and ``int`` exactly;
    dict entries whose key matches :data:`VOLATILE` (wall-clock seconds, a command line) are
    skipped, and texts are compared with their durations in seconds masked
    (:data:`SECONDS_IN_TEXT`).

    >>> compare_summaries({"a": [1, 2.0], "seconds": 3}, {"a": [1, 2.5], "seconds": 9})
    ['a[1]: 2.0, committed 2.5']
    """
    if isinstance(want, dict) and isinstance(got, dict):
        out: list[str] = []
        for key in sorted(set(got) | set(want), key=str):
            if VOLATILE.search(str(key)):
                continue
            path = f"{where}.{key}" if where else str(key)
            if key not in got:
                out.append(f"{path}: missing, committed {want[key]!r}")
            elif key not in want:
                out.append(f"{path}: {got[key]!r}, not committed")
            else:
                out += compare_summaries(got[key], want[key], path)
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{where}: {len(got)} entries, committed {len(want)}"]
        out = []
        for k, (g, w) in enumerate(zip(got, want, strict=True)):
            out += compare_summaries(g, w, f"{where}[{k}]")
        return out
    numbers = (int, float)
    if (
        isinstance(got, numbers)
        and isinstance(want, numbers)
        and not isinstance(got, bool)
        and not isinstance(want, bool)
        and (isinstance(got, float) or isinstance(want, float))
    ):
        if math.isclose(got, want, rel_tol=CHECK_RTOL, abs_tol=0.0):
            return []
    elif isinstance(got, str) and isinstance(want, str):
        if SECONDS_IN_TEXT.sub("_ s", got) == SECONDS_IN_TEXT.sub("_ s", want):
            return []
    elif type(got) is type(want) and got == want:
        return []
    return [f"{where}: {got!r}, committed {want!r}"]


def _quick_outputs(folder: Path) -> dict[str, Any]:
    """The JSON outputs of a run in ``folder`` (config.json and the check record excepted)."""
    return {
        path.name: json.loads(path.read_text(encoding="utf-8"))
        for path in sorted(folder.glob("*.json"))
        if path.name not in ("config.json", CHECK_FILE)
    }


def check_experiment(
    name: str,
    argv: Sequence[str] = (),
    *,
    record: bool = False,
    allow_dirty: bool = False,
) -> int:
    """Rerun ``python -m experiments.<name> --quick`` and compare with (or record) its record.

    The run goes to a temporary folder, in a subprocess (``PYTHONHASHSEED=0``, as the tests
    run the scripts). Its JSON outputs other than ``config.json`` are its summary: with
    ``record`` they are written to the results folder's :data:`CHECK_FILE` with the command
    and commit; else they are compared with that file (:func:`compare_summaries`), the
    differences printed.

    Args:
        name: the experiment (``experiments/<name>.py``).
        argv: the script's other arguments: ``--out DIR`` names the results folder (default
            ``experiments/results/<name>/``), the rest go to the run (``--check`` reruns
            with the arguments recorded, not these).
        record: write the record instead of comparing.
        allow_dirty: record from a dirty tree.

    Returns:
        0 when the rerun equals the record (or it was recorded), 1 when it differs, 2 when
        there is no record or the run failed.

    Raises:
        DirtyTreeError: when recording from a dirty tree without ``allow_dirty``.
    """
    args = list(argv)
    results = RESULTS_DIR / name
    if "--out" in args:
        k = args.index("--out")
        results = Path(args[k + 1])
        del args[k : k + 2]
    args = [a for a in args if a not in ("--quick", "--allow-dirty")]
    record_path = results / CHECK_FILE
    if record:
        problem = dirty_tree_problem()
        if problem is not None and not allow_dirty:
            raise DirtyTreeError(problem)
    else:
        if not record_path.is_file():
            print(
                f"experiments.{name} --check: no {record_path} to compare with; write it with "
                f"python -m experiments.{name} --record-check",
                file=sys.stderr,
            )
            return 2
        committed = json.loads(record_path.read_text(encoding="utf-8"))
        args = list(committed["args"])
    env = {**os.environ, "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg"}
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    with tempfile.TemporaryDirectory(prefix=f"{name}-check-") as tmp:
        command = [sys.executable, "-m", f"experiments.{name}", "--quick", "--out", tmp, *args]
        done = subprocess.run(command, cwd=root, env=env, check=False)
        if done.returncode != 0:
            print(f"experiments.{name} --quick exited {done.returncode}", file=sys.stderr)
            return 2
        outputs = _quick_outputs(Path(tmp))
    shown = " ".join(["python", "-m", f"experiments.{name}", "--quick", *args])
    if record:
        results.mkdir(parents=True, exist_ok=True)
        entry = {"command": shown, "args": args, **_git_commit(), "outputs": outputs}
        record_path.write_text(json.dumps(entry, indent=2) + "\n", encoding="utf-8")
        print(f"recorded {len(outputs)} JSON output(s) of `{shown}` in {record_path}")
        return 0
    differences = compare_summaries(outputs, committed["outputs"])
    if differences:
        print(
            f"experiments.{name} --check: `{shown}` differs from {record_path} (recorded at "
            f"{committed.get('git_commit')}) in {len(differences)} entries:",
            file=sys.stderr,
        )
        for line in differences:
            print(f"  {line}", file=sys.stderr)
        return 1
    print(f"experiments.{name} --check: `{shown}` equals {record_path}")
    return 0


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
        allow_dirty: write a run that is not ``--quick`` from a git tree with uncommitted
            changes (``config.json`` records ``git_dirty``).

    Attributes:
        dir: the folder (created).
        started: ``time.perf_counter()`` at creation, for :meth:`elapsed`.

    Raises:
        DirtyTreeError: for a run that is not quick from a dirty tree, unless ``allow_dirty``.
    """

    def __init__(
        self,
        name: str,
        out: str | Path | None = None,
        quick: bool = False,
        allow_dirty: bool = False,
    ) -> None:
        if not quick and not allow_dirty:
            problem = dirty_tree_problem()
            if problem is not None:
                raise DirtyTreeError(f"experiments.{name}: {problem}")
        self.name = name
        self.quick = quick
        default = RESULTS_DIR / (f"{name}-quick" if quick else name)
        self.dir = Path(out) if out is not None else default
        self.dir.mkdir(parents=True, exist_ok=True)
        self.started = time.perf_counter()

    @classmethod
    def from_args(cls, name: str, args: argparse.Namespace) -> Output:
        """The output of a run parsed by :func:`experiment_parser`.

        From its ``--out``, ``--quick`` and ``--allow-dirty``.
        """
        return cls(name, args.out, quick=args.quick, allow_dirty=args.allow_dirty)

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
