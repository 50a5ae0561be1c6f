"""Which run a command uses: ``--resume`` with nothing to resume, a search joining other runs,
``select`` and ``export`` naming the run they show (and ``--run`` picking another)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.cli import main
from agents.search.runs import stored_runs
from tests.support.cli import assert_one_line_error, run

SEARCH = ["--budget", "3", "--workers", "1", "--quiet"]


def search(capsys: pytest.CaptureFixture[str], db: Path, *argv: str) -> tuple[int, str, str]:
    return run(capsys, "search", *argv, *SEARCH, "--db", str(db))


@pytest.fixture
def two_runs(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> Path:
    """A database with run 1 (example1, 3 designs) and run 2 (example1, 2 designs)."""
    db = tmp_path / "two.sqlite"
    assert main(["search", "example1", *SEARCH, "--db", str(db)]) == 0
    argv = ["search", "example1", "--budget", "2", "--workers", "1", "--quiet", "--step", "5"]
    assert main([*argv, "--db", str(db)]) == 0
    capsys.readouterr()  # the searches' own output is not the test's
    return db


def test_resume_without_a_database_is_an_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "none.sqlite"
    code, _, err = search(capsys, db, "example1", "--resume")
    assert_one_line_error(code, err, "--resume", str(db), "drop --resume")
    assert not db.exists()


def test_resume_without_a_run_of_the_scene_is_an_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "one.sqlite"
    code, _, err = search(capsys, db, "example1")
    assert code == 0, err
    code, _, err = search(capsys, db, "figure7", "--resume")
    assert_one_line_error(code, err, "no run of scene 'figure7'", "run 1 (example1)", "drop")
    assert [r.scene for r in stored_runs(db)] == ["example1"]


def test_a_search_into_a_used_database_says_it_adds_a_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "used.sqlite"
    code, out, err = search(capsys, db, "example1")
    assert code == 0, err
    assert not err  # a new file: nothing to say
    assert f"results in run 1 of {db}" in out
    code, out, err = search(capsys, db, "figure7")
    assert code == 0, err
    assert err.splitlines() == [
        f"armbox: adding run 2 to {db}, which already holds run 1 (example1); "
        f"`armbox select {db} --run N` picks one"
    ]
    assert f"results in run 2 of {db}" in out


def test_select_names_the_run_it_shows(capsys: pytest.CaptureFixture[str], two_runs: Path) -> None:
    code, out, err = run(capsys, "select", str(two_runs))
    assert code == 0, err
    header = out.splitlines()[0]
    assert header.startswith("run 2 · example1 · 2 designs (")
    assert " · started " in header
    assert " · finished in " in header
    assert header.endswith("the latest of runs 1-2 (example1); --run N picks another")
    assert out.splitlines()[1] == ""
    assert out.splitlines()[2].startswith("| # | L1 (cm) |")
    code, out, err = run(capsys, "select", str(two_runs), "--run", "1")
    assert code == 0, err
    assert out.startswith("run 1 · example1 · 3 designs (")
    assert "one of runs 1-2 (example1)" in out.splitlines()[0]


def test_export_names_the_run_but_keeps_the_table_clean(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, two_runs: Path
) -> None:
    code, out, err = run(capsys, "export", str(two_runs), "--run", "1", "--format", "csv")
    assert code == 0, err
    assert out.startswith("#,L1 (cm)")
    assert err.startswith("run 1 · example1 · 3 designs")
    target = tmp_path / "t.md"
    code, out, err = run(capsys, "export", str(two_runs), "--out", str(target))
    assert code == 0, err
    assert out.startswith(f"wrote {target}: run 2 · example1 · 2 designs")
    assert target.read_text().startswith("| # | L1 (cm) |")


def test_an_unknown_run_names_the_runs_there(
    capsys: pytest.CaptureFixture[str], two_runs: Path
) -> None:
    for command in ("select", "export"):
        code, _, err = run(capsys, command, str(two_runs), "--run", "7")
        assert_one_line_error(code, err, "no run 7", "runs 1-2 (example1)")


def test_stored_runs_does_not_create_the_file(tmp_path: Path) -> None:
    db = tmp_path / "absent.sqlite"
    assert stored_runs(db) == []
    assert not db.exists()
