"""Helpers for the command line's tests: run ``armbox`` in-process, check a one-line error."""

from __future__ import annotations

import pytest

from agents.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """``armbox *argv`` in this process: (exit code, stdout, stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, err: str, *needles: str) -> None:
    """A refused command: exit 2 and one ``armbox: error:`` line holding every needle."""
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one stderr line, got:\n{err}"
    assert lines[0].startswith("armbox: error:"), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
