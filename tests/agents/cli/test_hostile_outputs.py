"""Hostile inputs against outputs, databases and messages (issue 21).

A scene file never chooses where files go; any name is shown as plain text; outputs are written
whole or not at all, after the results are committed; read-only commands never write a
database; and every broken machine (a full disk, a corrupt page, a read-only file, no Ray
cluster) is one ``armbox: error:`` line. Searches use tiny budgets on example1.
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import os
import shutil
import sqlite3
import subprocess
import sys
import types
from pathlib import Path

import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.cli import main
from agents.cli.outputs import ignore_patterns, run_outputs
from agents.heuristic_search import load_result
from agents.store import ResultStore, StoreError
from armbox_gym.core.files import atomic_path, atomic_write_text
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.names import NAME_LIMIT
from armbox_gym.scene.toml_io import toml_string, write_scene
from tests.support.cli import run

REPO = Path(__file__).resolve().parents[3]
SHIPPED = REPO / "armbox_gym" / "scene" / "shipped"
BUDGET = 12
SEARCH = ["--budget", str(BUDGET), "--workers", "1", "--quiet"]
HOSTILE_NAMES = ["../../x", "/abs/olute", "$\\frac{1}{$", "a $b$ c", "\N{GRINNING FACE} box", ""]


def one_line_error(code: int, err: str, *needles: str) -> str:
    """The one ``armbox: error:`` line of a refused command (exit 2), checked for ``needles``."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.strip().splitlines() if not line.startswith("armbox: adding")]
    assert len(lines) == 1, f"expected one stderr line, got:\n{err}"
    assert lines[0].startswith("armbox: error:"), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def scene_file(folder: Path, name: str, stem: str = "hostile", base: str = "example1") -> Path:
    """A copy of a shipped scene file whose ``name`` is ``name`` (TOML-escaped by hand)."""
    text = (SHIPPED / f"{base}.toml").read_text(encoding="utf-8")
    escaped = name.replace("\\", "\\\\").replace('"', '\\"')
    text = text.replace(f'name = "{base}"', f'name = "{escaped}"', 1)
    path = folder / f"{stem}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def searched(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A results database with one finished budgeted example1 search (copy it to change it)."""
    db = tmp_path_factory.mktemp("searched") / "r.sqlite"
    assert main(["search", "example1", *SEARCH, "--db", str(db)]) == 0
    return db


def copy_db(src: Path, folder: Path, name: str = "r.sqlite") -> Path:
    """A copy of a database, its WAL folded in (the copy is one self-contained file)."""
    dst = folder / name
    with sqlite3.connect(src) as a, sqlite3.connect(dst) as b:
        a.backup(b)
    return dst


# --------------------------------------------------------------------------- output names


def test_show_names_its_picture_after_the_file_not_the_scene_name(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    path = scene_file(tmp_path, "../../x")
    monkeypatch.chdir(work)
    code, out, err = run(capsys, "show", str(path))
    assert code == 0, err
    assert (work / "hostile.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.rglob("*.png")) == ["hostile.png"]
    assert "picture: hostile.png" in out


def test_calibrate_names_its_outputs_after_the_file_and_round_trips_an_emoji(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    name = "/abs \N{GRINNING FACE} box"
    path = scene_file(tmp_path, name)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    grid = ["--strengths", "0.3", "--thicknesses", "7.5", "--angles", "90", "--exponents", "2"]
    code, out, err = run(capsys, "calibrate", str(path), *grid, "--quiet")
    assert code == 0, err
    written = work / "hostile-calibrated.toml"
    assert (work / "hostile-calibrated.toml.report.txt").is_file()
    assert load_scene(written).name == name  # the `next:` file loads, the emoji intact
    assert sorted(p.name for p in work.iterdir()) == [
        "hostile-calibrated.toml",
        "hostile-calibrated.toml.report.txt",
    ]


def test_search_outputs_are_named_after_db_file_and_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = scene_file(tmp_path, "a/b $x$ ../c <i>d</i>")
    db = tmp_path / "out" / "res.sqlite"
    db.parent.mkdir()
    for run_id in (1, 2):
        code, out, err = run(capsys, "search", str(path), *SEARCH, "--db", str(db))
        assert code == 0, err
        for kind, file in run_outputs(db, "hostile", run_id).items():
            assert file.parent == db.parent, kind
            assert file.stat().st_size > 0, kind
    names = sorted(p.name for p in db.parent.iterdir() if not p.name.startswith("res.sqlite"))
    assert names == sorted(
        [".gitignore"]
        + [f"res-hostile-run{r}{s}" for r in (1, 2) for s in (".md", ".csv")]
        + [f"res-hostile-run{r}-{k}" for r in (1, 2) for k in ("report.html", "gallery.png")]
    )
    assert not list(tmp_path.glob("a*"))
    assert not (tmp_path / "out" / "a").exists()
    assert "a/b $x$ ../c <i>d</i>" in out  # the name is shown, as text
    page = (db.parent / "res-hostile-run1-report.html").read_text(encoding="utf-8")
    assert "<i>d</i>" not in page  # escaped in the page


def test_setup_names_its_outputs_after_the_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = scene_file(tmp_path, "../../../../tmp/evil", base="figure7")
    work = tmp_path / "w"
    work.mkdir()
    monkeypatch.chdir(work)
    code, _, err = run(capsys, "setup", str(path), "--budget", "1", "--quiet")
    assert code in (0, 1), err
    assert "Traceback" not in err
    assert (work / "hostile-setup.toml.report.txt").is_file()
    assert {p.name for p in work.iterdir()} <= {
        "hostile-setup.toml",
        "hostile-setup.toml.report.txt",
        "hostile-setup.toml.png",
    }


# --------------------------------------------------------------------------- names


@pytest.mark.parametrize(
    ("name", "what"),
    [
        ("a\x00b", "U+0000"),
        ("two\nlines", "U+000A"),
        ("tab\there", "U+0009"),
        ("esc\x1b[31m", "U+001B"),
        ("x" * (NAME_LIMIT + 1), f"at most {NAME_LIMIT}"),
    ],
)
def test_an_unprintable_or_long_name_is_a_scene_error_naming_the_key(
    tmp_path: Path, name: str, what: str
) -> None:
    text = (SHIPPED / "example1.toml").read_text(encoding="utf-8")
    quoted = toml_string(name)
    top = tmp_path / "top.toml"
    top.write_text(text.replace('name = "example1"', f"name = {quoted}", 1), encoding="utf-8")
    with pytest.raises(SceneError, match=r"top\.toml: name: .*" + what.replace("+", r"\+")):
        load_scene(top)
    prim = tmp_path / "prim.toml"
    prim.write_text(text.replace('name = "floor"', f"name = {quoted}", 1), encoding="utf-8")
    with pytest.raises(SceneError, match=r"primitive\[1\]\.name"):
        load_scene(prim)


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_any_printable_name_loads_and_is_drawn_as_plain_text(tmp_path: Path, name: str) -> None:
    from armbox_gym.render import draw_evaluation, draw_gallery, draw_scene
    from armbox_gym.sim.evaluation import evaluate_design

    scene = load_scene(scene_file(tmp_path, name))
    assert scene.name == name
    ev = evaluate_design(scene, scene.initial_design, record=True)
    draw_evaluation(scene, ev, tmp_path / "e.png")
    draw_gallery(scene, [ev], tmp_path / "g.png", scores=[1.0])
    renamed = dataclasses.replace(
        scene,
        primitives=tuple(dataclasses.replace(p, name=name) for p in scene.primitives),
    )
    ax = draw_scene(renamed, labels=True)
    ax.figure.savefig(tmp_path / "s.png")
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".png") == [
        "e.png",
        "g.png",
        "s.png",
    ]


def test_mathtext_in_a_name_would_fail_without_the_escape(tmp_path: Path) -> None:
    """The reference: matplotlib refuses ``$\\frac{1}{$`` as mathtext, so escaping is needed."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from armbox_gym.render.captions import math_safe

    fig = Figure()
    FigureCanvasAgg(fig)
    fig.suptitle("$\\frac{1}{$ $S_{02}$")
    with pytest.raises(ValueError):
        fig.savefig(tmp_path / "raw.png")
    fig = Figure()
    FigureCanvasAgg(fig)
    fig.suptitle(math_safe("$\\frac{1}{$") + " $S_{02}$")
    fig.savefig(tmp_path / "safe.png")


def test_the_gallery_says_lower_p_is_better_and_has_a_legend(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import armbox_gym.render.gallery as gallery
    from armbox_gym.sim.evaluation import evaluate_design

    seen = {}

    def keep(fig, path):  # noqa: ANN001, ANN202
        seen["title"] = fig._suptitle.get_text()
        seen["legend"] = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
        return Path(path)

    monkeypatch.setattr(gallery, "save_figure", keep)
    scene = load_scene("example1")
    ev = evaluate_design(scene, scene.initial_design, record=True)
    gallery.draw_gallery(scene, [ev, ev], tmp_path / "g.png", scores=[1.0, 2.0])
    assert "lower P is better" in seen["title"]
    assert {"crash", "base", "end-effector path", "target workspace"} <= set(seen["legend"])


# --------------------------------------------------------------------------- TOML writer


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_the_toml_writer_round_trips_every_unicode_string(text: str) -> None:
    assert tomllib.loads(f"k = {toml_string(text)}\n")["k"] == text


@given(st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")), max_size=NAME_LIMIT))
@settings(max_examples=25, deadline=None)
def test_a_written_scene_reads_back_with_its_name(tmp_path_factory, text: str) -> None:  # noqa: ANN001
    if not text.isprintable():
        return
    scene = dataclasses.replace(load_scene("figure7"), name=text)
    path = tmp_path_factory.mktemp("w") / "s.toml"
    write_scene(scene, path)
    assert load_scene(path).name == text


# --------------------------------------------------------------------------- atomic writes


def test_a_failed_write_leaves_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "table.md"
    target.write_text("old", encoding="utf-8")

    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space"):
        atomic_write_text(target, "new " * 1000)
    assert target.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]
    monkeypatch.undo()

    def interrupted() -> None:
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted()
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]
    assert atomic_write_text(target, "new").read_text(encoding="utf-8") == "new"


def test_a_closed_stdout_still_gets_every_output_written(tmp_path: Path) -> None:
    """``armbox search example1 | head -1``: report and gallery written, then exit 141.

    The reader is gone before the search prints anything (its end of the pipe closed at once),
    which is what ``head`` does to a longer output; a real ``head`` may race the writer.
    """
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    db = tmp_path / "p.sqlite"
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "agents.cli", "search", "example1", "--db", str(db), *SEARCH],
            cwd=tmp_path,
            env=env,
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=240,
        )
    finally:
        os.close(write_end)
    assert done.returncode == 141, done.stderr
    assert "Traceback" not in done.stderr
    for kind, file in run_outputs(db, "example1", 1).items():
        assert file.stat().st_size > 0, kind
    assert len(load_result(db).records) == BUDGET


def test_resuming_a_finished_run_changes_nothing_and_says_so(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    db = copy_db(searched, tmp_path)
    base = ["search", "example1", "--workers", "1", "--quiet", "--db", str(db)]
    code, out, err = run(capsys, *base, "--step", "50")  # a second run, to convergence
    assert code == 0, err
    assert "(converged)" in out
    outputs = run_outputs(db, "example1", 2)
    before = {k: (digest(p), p.stat().st_mtime_ns) for k, p in outputs.items()}
    with ResultStore(db, readonly=True) as store:
        finished, count = store.get_run(2).finished, len(store.results(2))
    for budget in (None, "5", str(count), str(10 * count)):
        extra = ["--budget", budget] if budget else []
        code, out, err = run(capsys, *base, "--step", "50", "--resume", *extra)
        assert code == 0, err
        assert f"run 2 (example1) in {db} already finished" in out
        assert "nothing rewritten" in out
    assert {k: (digest(p), p.stat().st_mtime_ns) for k, p in outputs.items()} == before
    with ResultStore(db, readonly=True) as store:
        assert store.get_run(2).finished == finished
        assert len(store.results(2)) == count


# --------------------------------------------------------------------------- read-only commands


@pytest.mark.parametrize("command", ["select", "export", "report"])
def test_read_only_commands_never_create_or_change_a_database(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path, command: str
) -> None:
    missing = tmp_path / "missing.sqlite"
    code, _, err = run(capsys, command, str(missing))
    one_line_error(code, err, "missing.sqlite")
    assert not missing.exists()
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    code, _, err = run(capsys, command, str(empty))
    one_line_error(code, err, "empty", "0 bytes")
    assert empty.read_bytes() == b""
    db = copy_db(searched, tmp_path)
    before = digest(db)
    extra = ["--top", "1", "--out", str(tmp_path / "r.html")] if command == "report" else []
    code, _, err = run(capsys, command, str(db), *extra)
    assert code == 0, err
    assert digest(db) == before  # (SQLite's -wal/-shm reader files may appear beside it)


def test_select_reads_an_old_schema_without_migrating_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    db = copy_db(searched, tmp_path)
    with sqlite3.connect(db) as conn:  # make it a version 1 database (no contact columns)
        conn.execute("ALTER TABLE designs DROP COLUMN max_penetration")
        conn.execute("ALTER TABLE designs DROP COLUMN contact_steps")
        conn.execute("UPDATE meta SET value = '1' WHERE key = 'version'")
        conn.execute("PRAGMA user_version = 1")
    before = digest(db)
    code, out, err = run(capsys, "select", str(db))
    assert code == 0, err
    assert f"{BUDGET} designs" in out
    assert digest(db) == before


# --------------------------------------------------------------------------- which database


def _optuna_db(path: Path) -> Path:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    optuna.create_study(storage=f"sqlite:///{path}", study_name="other")
    return path


def test_setup_and_search_refuse_each_others_databases(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    results = copy_db(searched, tmp_path)
    before = digest(results)
    code, _, err = run(capsys, "setup", "figure7", "--budget", "1", "--quiet", "--db", str(results))
    one_line_error(code, err, "armbox results database", "not a set-up database")
    assert digest(results) == before
    study = _optuna_db(tmp_path / "study.sqlite")
    before = digest(study)
    code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(study))
    one_line_error(code, err, "Optuna study database", "not an armbox results file")
    assert digest(study) == before
    text = tmp_path / "notes.sqlite"
    text.write_text("just some notes\n")
    code, _, err = run(capsys, "setup", "figure7", "--budget", "1", "--quiet", "--db", str(text))
    one_line_error(code, err, "not a SQLite database")
    assert text.read_text() == "just some notes\n"


def test_a_failed_setup_resume_creates_no_database(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "none.sqlite"
    code, _, err = run(capsys, "setup", "figure7", "--resume", "--db", str(db), "--quiet")
    one_line_error(code, err, "nothing to resume", "none.sqlite")
    assert not db.exists()


def test_setup_refuses_a_negative_seed(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "setup", "figure7", "--seed", "-1")
    one_line_error(code, err, "--seed", ">= 0")


def test_out_refuses_a_hard_link_of_the_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    path = scene_file(tmp_path, "linked")
    link = tmp_path / "link.toml"
    os.link(path, link)
    before = digest(path)
    code, _, err = run(capsys, "calibrate", str(path), "--out", str(link), "--quiet")
    one_line_error(code, err, "--out", "is the input file")
    code, _, err = run(capsys, "setup", str(path), "--out", str(link), "--quiet")
    one_line_error(code, err, "--out", "is the input file")
    assert digest(path) == before
    db = copy_db(searched, tmp_path)
    os.link(db, tmp_path / "db-link.sqlite")
    before = digest(db)
    for command in ("export", "report"):
        code, _, err = run(capsys, command, str(db), "--out", str(tmp_path / "db-link.sqlite"))
        one_line_error(code, err, "--out", "is the input file")
    assert digest(db) == before


# --------------------------------------------------------------------------- broken machines


def test_db_or_out_in_a_missing_folder_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    db = tmp_path / "no" / "r.sqlite"
    code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
    one_line_error(code, err, "--db", "does not exist")
    assert not db.parent.exists()
    code, _, err = run(capsys, "export", str(searched), "--out", str(tmp_path / "nowhere/x.md"))
    one_line_error(code, err, "--out", "nowhere")


def _corrupt(db: Path) -> Path:
    data = bytearray(db.read_bytes())
    page = 4096
    data[page : len(data)] = b"\xab" * (len(data) - page)  # every page after the first
    db.write_bytes(bytes(data))
    return db


@pytest.mark.parametrize(
    "argv",
    [
        ["search", "example1", *SEARCH],
        ["search", "example1", *SEARCH, "--resume"],
        ["select"],
        ["report"],
    ],
    ids=["search", "resume", "select", "report"],
)
def test_a_corrupt_page_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path, argv: list[str]
) -> None:
    db = _corrupt(copy_db(searched, tmp_path))
    full = [*argv[:2], "--db", str(db), *argv[2:]] if argv[0] == "search" else [*argv, str(db)]
    code, _, err = run(capsys, *full)
    one_line_error(code, err, "corrupt", "r.sqlite")


class _Conn:
    """A SQLite connection whose writes fail as SQLite reports ``message`` (a broken disk)."""

    def __init__(self, conn: sqlite3.Connection, message: str) -> None:
        self._conn, self._message = conn, message

    def execute(self, sql: str, *args: object) -> sqlite3.Cursor:
        if sql.lstrip().upper().startswith(("INSERT", "UPDATE", "PRAGMA JOURNAL_MODE")):
            raise sqlite3.OperationalError(self._message)
        return self._conn.execute(sql, *args)

    def executemany(self, sql: str, rows: object) -> sqlite3.Cursor:
        raise sqlite3.OperationalError(self._message)

    def __getattr__(self, name: str) -> object:
        return getattr(self._conn, name)


@pytest.mark.parametrize(
    ("message", "said"),
    [
        ("database or disk is full", "the disk is full"),
        ("attempt to write a readonly database", "read-only"),
    ],
)
def test_a_full_disk_or_read_only_database_is_one_line(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    searched: Path,
    monkeypatch: pytest.MonkeyPatch,
    message: str,
    said: str,
) -> None:
    db = copy_db(searched, tmp_path)
    connect = sqlite3.connect

    def broken(path: object, *args: object, **kwargs: object) -> object:
        conn = connect(path, *args, **kwargs)  # type: ignore[arg-type]
        return conn if kwargs.get("uri") else _Conn(conn, message)

    monkeypatch.setattr(sqlite3, "connect", broken)
    code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
    line = one_line_error(code, err, said, "r.sqlite")
    assert "corrupt" not in line


def test_a_valid_database_in_a_read_only_folder_is_not_called_corrupt(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    searched: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """What SQLite says when it cannot make the -wal/-shm files (as root we cannot chmod)."""
    db = copy_db(searched, tmp_path)
    connect = sqlite3.connect

    def no_wal(path: object, *args: object, **kwargs: object) -> object:
        if not kwargs.get("uri"):
            raise sqlite3.OperationalError("unable to open database file")
        return connect(path, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(sqlite3, "connect", no_wal)
    code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
    line = one_line_error(code, err, "r.sqlite", "not writable")
    assert "corrupt" not in line
    code, out, err = run(capsys, "select", str(db))  # reading needs no write access
    assert code == 0, err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through read-only permissions")
def test_a_real_read_only_folder(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    db = copy_db(searched, folder)
    folder.chmod(0o555)
    try:
        code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
        assert "corrupt" not in one_line_error(code, err, "r.sqlite")
        code, _, err = run(capsys, "select", str(db))
        assert code == 0, err
    finally:
        folder.chmod(0o755)


def test_a_full_disk_under_the_store_or_the_gallery_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from matplotlib.figure import Figure

    import agents.store as store_module

    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    db = tmp_path / "r.sqlite"
    with monkeypatch.context() as m:
        m.setattr(store_module.ResultStore, "add_rows", full)
        code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
        one_line_error(code, err, "No space left on device", "r.sqlite")
    gallery = run_outputs(db, "example1", 2)["gallery"]
    gallery.write_bytes(b"old picture")
    with monkeypatch.context() as m:
        m.setattr(Figure, "savefig", full)
        code, _, err = run(capsys, "search", "example1", *SEARCH, "--db", str(db))
        one_line_error(code, err, "No space left on device", gallery.name, "results are safe")
    assert gallery.read_bytes() == b"old picture"
    assert run_outputs(db, "example1", 2)["report"].stat().st_size > 0
    assert len(load_result(db, 2).records) == BUDGET
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_a_full_disk_under_setups_storage_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import optuna
    import sqlalchemy.exc

    def full(*args: object, **kwargs: object) -> None:
        raise sqlalchemy.exc.OperationalError(
            "INSERT", {}, sqlite3.OperationalError("database or disk is full")
        )

    from agents.setup.run import BATCH_KEY

    real = optuna.study.Study.set_user_attr

    def failing(error: object) -> object:
        # the batched set-up stores a batch as one user attribute of the study (the first
        # write of a trial), the one-at-a-time set-up a trial with add_trial
        def set_user_attr(self: object, key: str, value: object) -> None:
            if key.startswith(BATCH_KEY):
                error()  # type: ignore[operator]
            real(self, key, value)  # type: ignore[arg-type]

        return set_user_attr

    monkeypatch.setattr(optuna.study.Study, "set_user_attr", failing(full))
    monkeypatch.setattr(optuna.study.Study, "add_trial", full)
    db = tmp_path / "s.sqlite"
    code, _, err = run(capsys, "setup", "figure7", "--budget", "1", "--quiet", "--db", str(db))
    one_line_error(code, err, "the disk is full", "s.sqlite")

    def oserror(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(optuna.study.Study, "set_user_attr", failing(oserror))
    monkeypatch.setattr(optuna.study.Study, "add_trial", oserror)
    db2 = tmp_path / "s2.sqlite"
    code, _, err = run(capsys, "setup", "figure7", "--budget", "1", "--quiet", "--db", str(db2))
    one_line_error(code, err, "No space left on device", "s2.sqlite")


def _fake_ray(monkeypatch: pytest.MonkeyPatch, error: BaseException) -> list[dict]:
    calls: list[dict] = []
    ray = types.ModuleType("ray")

    def init(**kwargs: object) -> None:
        calls.append(kwargs)
        raise error

    ray.init = init  # type: ignore[attr-defined]
    ray.is_initialized = lambda: False  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ray", ray)
    return calls


@pytest.mark.parametrize(
    ("address", "error"),
    [
        ("auto", ConnectionError("Could not find any running Ray instance.")),
        ("10.255.255.1:6379", ConnectionError("Failed to connect to GCS at 10.255.255.1:6379")),
        ("ray://nowhere:10001", ConnectionError("ray client connection timeout")),
        ("::not an address::", ValueError("Invalid address ::not an address::")),
    ],
    ids=["no-cluster", "unreachable", "client", "malformed"],
)
def test_ray_address_errors_are_one_line_before_any_run_is_stored(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    address: str,
    error: BaseException,
) -> None:
    calls = _fake_ray(monkeypatch, error)
    db = tmp_path / "r.sqlite"
    argv = ["search", "example1", "--quiet", "--backend", "ray", "--address", address]
    code, _, err = run(capsys, *argv, "--db", str(db))
    one_line_error(code, err, repr(address), "ray start --head")
    assert [c["address"] for c in calls] == [address]
    assert not db.exists() or ResultStore(db, readonly=True).runs() == []


@pytest.mark.parametrize(
    ("sql", "said"),
    [
        ("UPDATE designs SET outcome = 'exploded' WHERE seq = 0", "not a design result"),
        ("UPDATE runs SET settings = '{not json'", "settings are not search settings"),
        ("UPDATE meta SET value = 'two' WHERE key = 'version'", "not a whole number"),
        ("UPDATE designs SET steps = 'many' WHERE seq = 1", "not a design result"),
        ("UPDATE designs SET lengths = 'long' WHERE seq = 1", "not a design result"),
    ],
    ids=["outcome", "settings", "version", "steps", "lengths"],
)
def test_crafted_rows_in_report_are_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path, sql: str, said: str
) -> None:
    db = copy_db(searched, tmp_path)
    with sqlite3.connect(db) as conn:
        conn.execute(sql)
    for command in ("report", "select"):
        code, _, err = run(capsys, command, str(db))
        one_line_error(code, err, said)


# --------------------------------------------------------------------------- messages


@pytest.mark.parametrize(("db", "hint"), [(None, "nothing was stored"), ("s.sqlite", "--resume")])
def test_ctrl_c_of_setup_says_what_can_be_resumed(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    db: str | None,
    hint: str,
) -> None:
    import agents.cli.setup as cli_setup

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_setup, "setup_with_fallback", interrupted)
    monkeypatch.chdir(tmp_path)
    extra = ["--db", db] if db else []
    code, _, err = run(capsys, "setup", "figure7", "--quiet", *extra)
    assert code == 130
    assert hint in err
    if db is None:
        assert "--resume" not in err


def test_report_without_out_does_not_blame_out(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    db = copy_db(searched, tmp_path)
    from agents.report import report_path

    report_path(db, "example1", 1).mkdir()  # the default path is taken by a folder
    code, _, err = run(capsys, "report", str(db), "--top", "1")
    line = one_line_error(code, err, "is a folder")
    assert "--out:" not in line


def test_the_report_names_the_database_by_its_file_name_only(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    folder = tmp_path / "private-user-folder"
    folder.mkdir()
    db = copy_db(searched, folder)
    out = tmp_path / "page.html"
    code, _, err = run(capsys, "report", str(db.resolve()), "--top", "1", "--out", str(out))
    assert code == 0, err
    page = out.read_text(encoding="utf-8")
    assert "private-user-folder" not in page
    assert str(tmp_path) not in page
    assert '"store":"r.sqlite"' in page.replace(" ", "")


def test_the_search_outputs_are_ignored_by_git(tmp_path: Path) -> None:
    git = shutil.which("git")
    if git is None:
        pytest.skip("no git")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    subprocess.run([git, "init", "-q", str(tmp_path)], check=True)
    done = subprocess.run(
        [sys.executable, "-m", "agents.cli", "search", "example1", *SEARCH],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert done.returncode == 0, done.stderr
    status = subprocess.run(
        [git, "status", "--porcelain", "--untracked-files=all"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert status == ["??", ".gitignore"]
    assert run_outputs(tmp_path / "armbox-results.sqlite", "example1", 1)["md"].exists()
    # a second search extends nothing: every line is there already
    before = (tmp_path / ".gitignore").read_text()
    assert all(line in before.splitlines() for line in ignore_patterns("armbox-results.sqlite"))


def test_the_repository_gitignore_covers_the_main_job(tmp_path: Path) -> None:
    """Run from the repository's root, the main job must not dirty it (the lines are there)."""
    lines = (REPO / ".gitignore").read_text().splitlines()
    assert all(line in lines for line in ignore_patterns("armbox-results.sqlite"))


def test_the_readme_names_the_main_jobs_outputs() -> None:
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    for kind, path in run_outputs("armbox-results.sqlite", "example1", 1).items():
        assert f"`{path.name}`" in readme, kind


def test_store_errors_name_the_file(tmp_path: Path) -> None:
    (tmp_path / "e.sqlite").write_bytes(b"")
    with pytest.raises(StoreError, match="empty file"):
        ResultStore(tmp_path / "e.sqlite", readonly=True)
    with pytest.raises(StoreError, match="folder .* does not exist"):
        ResultStore(tmp_path / "no" / "r.sqlite")
