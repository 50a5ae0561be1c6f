"""Where the commands write: output names from file names, never from file contents.

A scene's ``name`` is display text (it may be ``../../x``); the default outputs are named after
the scene *file*'s own stem (a shipped scene's file is its name) and the database's stem, in
the current folder or beside the database. ``--out`` is refused when it is one of the inputs
(the same file, a hard link included, :func:`os.path.samefile`) or its folder is missing.

The search's outputs beside its database are listed in a ``.gitignore`` there
(:func:`ignore_outputs`), so a search run inside a repository leaves ``git status`` clean.
"""

from __future__ import annotations

import os
from pathlib import Path

from agents.cli.args import CliError
from agents.report import report_path
from armbox_gym.core.files import atomic_write_text
from armbox_gym.scene.model import Scene

__all__ = [
    "check_out",
    "ignore_outputs",
    "ignore_patterns",
    "run_outputs",
    "scene_stem",
]

IGNORE_HEADER = "# armbox search outputs (written by armbox search)"
"""The comment above the lines :func:`ignore_outputs` adds to a ``.gitignore``."""


def scene_stem(scene: Scene) -> str:
    """The stem output names start with: the scene file's own (a shipped scene's is its name)."""
    if scene.path is not None:
        stem = Path(scene.path).stem
        if stem not in ("", ".", ".."):
            return stem
    return "scene"


def run_outputs(db: str | Path, stem: str, run_id: int) -> dict[str, Path]:
    """The files a search run writes beside its database, by kind (md, csv, report, gallery).

    Named ``<db stem>-<scene file stem>-run<N>``, so two runs of one scene in one database
    write two sets, and nothing in a scene file chooses the folder.

    >>> {k: v.as_posix() for k, v in run_outputs("out/r.sqlite", "example1", 2).items()}
    ... # doctest: +NORMALIZE_WHITESPACE
    {'md': 'out/r-example1-run2.md', 'csv': 'out/r-example1-run2.csv',
     'report': 'out/r-example1-run2-report.html', 'gallery': 'out/r-example1-run2-gallery.png'}
    """
    base = Path(db)
    head = f"{base.stem}-{stem}-run{run_id}"
    return {
        "md": base.with_name(f"{head}.md"),
        "csv": base.with_name(f"{head}.csv"),
        "report": report_path(db, stem, run_id),
        "gallery": base.with_name(f"{head}-gallery.png"),
    }


def check_out(out: str | Path, *inputs: str | Path | None, flag: str = "--out") -> Path:
    """``out`` if it can be written: its folder exists and it is none of ``inputs``.

    Raises:
        CliError: if the folder is missing, ``out`` is a folder, or ``out`` is an input file
            (the same inode: the same path, a symbolic or a hard link).
    """
    path = Path(out)
    if not path.parent.is_dir():
        raise CliError(f"{flag}: folder {path.parent} does not exist")
    if path.is_dir():
        raise CliError(f"{flag}: {path} is a folder; give a file name")
    for given in inputs:
        if given is None or not path.exists() or not Path(given).exists():
            continue
        try:
            same = os.path.samefile(path, given)
        except OSError:
            continue
        if same:
            raise CliError(f"{flag}: {path} is the input file {given}; refusing to overwrite it")
    return path


def ignore_patterns(db: str | Path) -> list[str]:
    """The ``.gitignore`` lines covering a database and the outputs written beside it."""
    p = Path(db)
    return [
        p.name,
        f"{p.name}-wal",
        f"{p.name}-shm",
        f"{p.stem}-*.md",
        f"{p.stem}-*.csv",
        f"{p.stem}-*-report.html",
        f"{p.stem}-*-gallery.png",
    ]


def ignore_outputs(db: str | Path) -> Path | None:
    """Write (or extend) the ``.gitignore`` beside ``db`` with :func:`ignore_patterns`.

    Lines already there are not repeated; a file holding them all is left untouched.

    Returns:
        The ``.gitignore`` if it was written, else None.
    """
    path = Path(db).with_name(".gitignore")
    old = path.read_text(encoding="utf-8") if path.is_file() else ""
    have = {line.strip() for line in old.splitlines()}
    missing = [line for line in ignore_patterns(db) if line not in have]
    if not missing:
        return None
    sep = "" if not old or old.endswith("\n") else "\n"
    block = ([] if IGNORE_HEADER in have else [IGNORE_HEADER]) + missing
    atomic_write_text(path, old + sep + "\n".join(block) + "\n")
    return path
