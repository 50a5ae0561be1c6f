"""The ``armbox`` command line end to end on example1, in-process and as a subprocess.

Searches use ``--budget`` so they stay at a few dozen designs; ``evaluate_design_cached`` makes
repeated in-process searches of the same designs cheap.
"""

from __future__ import annotations

import csv
import io
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agents.cli import main
from agents.heuristic_search import load_result
from tests.support.cli import assert_one_line_error, run

REPO = Path(__file__).resolve().parents[3]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
BUDGET = 25
DESIGN_ERROR = (
    "--design: expected link lengths in cm separated by commas or spaces, like 100,110,75,60,50; "
    "got '100;110'"
)
ZERO_WEIGHTS = "dof=0,coar=0,joint_displacement=0,manipulability=0,steps=0"


def rows(db: Path) -> list[tuple]:
    """(seq, design, parent, generation, outcome, steps) of the latest run in ``db``."""
    result = load_result(db)
    return [
        (r.seq, r.design, r.parent, r.generation, r.evaluation.outcome, r.evaluation.steps)
        for r in result.records
    ]


@pytest.fixture(scope="module")
def searched(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The database of one budgeted example1 search."""
    db = tmp_path_factory.mktemp("search") / "tmp.sqlite"
    argv = ["search", "example1", "--budget", str(BUDGET), "--workers", "1"]
    code = main([*argv, "--db", str(db), "--quiet"])
    assert code == 0
    return db


# --------------------------------------------------------------------------- happy paths


def test_scenes_lists_the_shipped_scenes(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "scenes")
    assert code == 0, err
    names = [line.split()[0] for line in out.splitlines()]
    assert "example1" in names
    assert "figure7" in names
    assert "100, 110, 75, 60, 50" in out  # example1's initial design


def test_show_writes_a_png(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "tmp.png"
    code, out, err = run(capsys, "show", "example1", "--out", str(png))
    assert code == 0, err
    assert "success" in out
    assert png.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize(
    "text",
    ["100 110 75 60 50", "100, 110, 75, 60, 50", "100,110 75,  60 ,50", " 100,110,75,60,50,"],
)
def test_design_takes_commas_or_spaces(text: str) -> None:
    """``--design "100 100 80 70 50"`` is five links, not one of 100100807050 cm."""
    from agents.cli import build_parser

    args = build_parser().parse_args(["show", "example1", "--design", text])
    assert args.design == (100.0, 110.0, 75.0, 60.0, 50.0)


def test_show_with_a_space_separated_design(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    png = tmp_path / "tmp.png"
    code, out, err = run(
        capsys, "show", "example1", "--design", "100 110 85 50 50", "--out", str(png)
    )
    assert code == 0, err
    assert "(100.0, 110.0, 85.0, 50.0, 50.0)" in out


def test_search_prints_a_table_and_writes_outputs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "tmp.sqlite"
    argv = ["search", "example1", "--budget", str(BUDGET), "--workers", "1", "--quiet"]
    code, out, err = run(capsys, *argv, "--db", str(db))
    assert code == 0, err
    assert f"{BUDGET} designs tested" in out
    assert "| # | L1 (cm) |" in out
    table_rows = [line for line in out.splitlines() if line.startswith("| 1 |")]
    assert len(table_rows) == 1
    md = tmp_path / "tmp-example1-run1.md"
    csv_path = tmp_path / "tmp-example1-run1.csv"
    gallery = tmp_path / "tmp-example1-run1-gallery.png"
    report = tmp_path / "tmp-example1-run1-report.html"
    assert md.read_text().startswith("| # | L1 (cm) |")
    assert f"report: {report}" in out
    assert report.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    header = next(csv.reader(io.StringIO(csv_path.read_text())))
    assert header[:2] == ["#", "L1 (cm)"]
    assert gallery.read_bytes()[:8] == PNG_MAGIC
    assert len(rows(db)) == BUDGET
    assert not err  # --quiet: no progress bar


def test_resume_continues_and_ends_with_the_same_rows(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    full_db = searched
    db = tmp_path / "part.sqlite"
    base = ["search", "example1", "--workers", "1", "--quiet", "--db", str(db)]
    code, _, err = run(capsys, *base, "--budget", "10")
    assert code == 0, err
    assert len(rows(db)) == 10
    # Resuming with a larger budget continues the same run up to it ...
    code, out, err = run(capsys, *base, "--budget", str(BUDGET), "--resume")
    assert code == 0, err
    assert f"{BUDGET} designs tested" in out
    assert rows(db) == rows(full_db)
    assert len(load_result(db).records) == BUDGET
    # ... and resuming a finished budget adds nothing.
    code, _, err = run(capsys, *base, "--budget", str(BUDGET), "--resume")
    assert code == 0, err
    assert rows(db) == rows(full_db)


def test_select_reranks(capsys: pytest.CaptureFixture[str], searched: Path) -> None:
    db = searched
    code, out, err = run(capsys, "select", str(db), "--top", "3", "--weights", "dof=2")
    assert code == 0, err
    numbered = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(numbered) == 1 + 3  # header + top 3
    # dof=2 adds one DOF/DOF_max (= 1 for 5-DOF designs) to every P of the default weights
    code, default, _ = run(capsys, "select", str(db), "--top", "3")
    assert code == 0
    # the table starts after select's header line naming the run and a blank line
    assert default.splitlines()[0].startswith("run 1 · example1 · ")
    p_default = [float(line.rsplit("|", 2)[1]) for line in default.splitlines()[4:7]]
    p_dof2 = [float(line.rsplit("|", 2)[1]) for line in out.splitlines()[4:7]]
    assert p_dof2 == pytest.approx([p + 1 for p in p_default], abs=0.011)


def test_export_csv_and_md(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, searched: Path
) -> None:
    db = searched
    code, out, err = run(capsys, "export", str(db), "--format", "csv")
    assert code == 0, err
    table = list(csv.reader(io.StringIO(out)))
    assert table[0][:2] == ["#", "L1 (cm)"]
    n_success = len(load_result(db).successes())
    assert len(table) == 1 + n_success
    md = tmp_path / "out.md"
    code, out, err = run(capsys, "export", str(db), "--format", "md", "--out", str(md))
    assert code == 0, err
    assert str(md) in out
    text = md.read_text()
    assert text.startswith("| # | L1 (cm) |")
    assert len(text.splitlines()) == 2 + n_success


# --------------------------------------------------------------------------- user errors


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["show", "nosuchscene"], "nosuchscene"),
        (["search", "nosuchscene", "--budget", "2"], "nosuchscene"),
        (["show", "example1", "--design", "1,x"], "design"),
        (["show", "example1", "--design", "100;110"], DESIGN_ERROR),
        (["show", "example1", "--design", ""], "expected link lengths in cm"),
        (["search", "example1", "--design", "100/110", "--budget", "2"], "commas or spaces"),
        (["show", "example1", "--design", "100,-110,75,60,50"], ">= 0"),
        (["show", "example1", "--design", "100,nan,75,60,50"], "finite"),
        (["show", "example1", "--design", "100,110,75"], "5 links"),
        (["show", "example1", "--design", "0,0,0,0,0"], "non-zero"),
        (["search", "example1", "--reduce-link", "9", "--budget", "2"], "--reduce-link"),
        (["search", "example1", "--reduce-link", "0", "--budget", "2"], "1..5"),
        (["search", "example1", "--budget", "0"], "--budget"),
        (["select", "DB", "--weights", "foo=1"], "foo=1"),
        (["select", "DB", "--weights", "dof=x"], "dof"),
        (["select", "DB", "--weights", "dof=-1"], "weight 'dof' is -1.0: weights must be >= 0"),
        (["search", "example1", "--weights", "coar=-0.5", "--budget", "2"], "must be >= 0"),
        (["export", "DB", "--weights", ZERO_WEIGHTS], "all weights are 0"),
        (["export", "DB", "--format", "xml"], "--format"),
        (["nosuchcommand"], "nosuchcommand"),
        ([], "command"),
    ],
)
def test_bad_arguments_are_one_line_errors(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    searched: Path,
    argv: list[str],
    needle: str,
) -> None:
    db = searched
    argv = [str(db) if a == "DB" else a for a in argv]
    if argv and argv[0] == "search":
        argv += ["--db", str(tmp_path / "never.sqlite"), "--quiet"]
    code, out, err = run(capsys, *argv)
    assert_one_line_error(code, err, needle)
    assert not (tmp_path / "never.sqlite").exists()


@pytest.mark.parametrize("command", ["select", "export"])
def test_missing_database(capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str) -> None:
    missing = tmp_path / "missing.sqlite"
    code, _, err = run(capsys, command, str(missing))
    assert_one_line_error(code, err, "missing.sqlite")
    assert not missing.exists()


@pytest.mark.parametrize(
    "content",
    [b"\x00not a database" + os.urandom(64), b"SQLite format 3\x00" + b"\xde\xad\xbe\xef" * 64],
    ids=["garbage", "bad-sqlite-body"],
)
@pytest.mark.parametrize("command", ["select", "export", "search"])
def test_corrupt_database_is_refused_and_untouched(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str, content: bytes
) -> None:
    db = tmp_path / "corrupt.sqlite"
    db.write_bytes(content)
    argv = [command, str(db)]
    if command == "search":
        argv = ["search", "example1", "--db", str(db), "--budget", "2", "--quiet"]
    code, _, err = run(capsys, *argv)
    assert_one_line_error(code, err, "corrupt.sqlite")
    assert db.read_bytes() == content
    assert sorted(p.name for p in tmp_path.iterdir()) == ["corrupt.sqlite"]  # no -journal etc.


def test_calibrate(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out_toml = tmp_path / "cal.toml"
    code, out, err = run(capsys, "calibrate", "figure7", "--out", str(out_toml), "--quiet")
    assert code == 0, err
    assert out_toml.exists()
    assert out.strip()


def test_calibrate_is_an_alias_that_prints_the_call_it_runs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The first line is set-up's grid strategy as a call; running that call gives the same."""
    from agents.setup import calibrate
    from armbox_gym.scene.library import load_scene

    out_toml = tmp_path / "cal.toml"
    argv = ["calibrate", "figure7", "--strengths", "0.3", "0.5", "--exponents", "1", "--quiet"]
    code, out, err = run(capsys, *argv, "--out", str(out_toml))
    assert code == 0, err
    first = out.splitlines()[0]
    assert first.startswith("runs agents.setup.calibrate.calibrate('figure7', design=[")
    assert "strengths=[0.3, 0.5], thicknesses=None, angles=None, exponents=[1.0]" in first
    direct = calibrate(load_scene("figure7"), strengths=[0.3, 0.5], exponents=[1.0])
    assert direct.report() in out


def test_calibrate_grid_flags(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The grid flags of set-up by a grid (agents.setup.calibrate)."""
    out_toml = tmp_path / "cal.toml"
    argv = ["calibrate", "figure7", "--strengths", "0.2", "0.5", "--exponents", "1"]
    code, out, err = run(capsys, *argv, "--out", str(out_toml), "--progress")
    assert code == 0, err
    assert "best of" in out
    assert "strength=0.2" in err  # --progress: one line per grid point
    assert "strength=0.5" in err
    code, _, err = run(capsys, "calibrate", "figure7", "--angles", "30", "--quiet")
    assert_one_line_error(code, err, "angles")


def test_calibrate_with_no_working_setting(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Exit 1, no scene file, the report printed and saved, one stderr line naming both."""
    out_toml = tmp_path / "tuned.toml"
    argv = ["calibrate", "example1", "--design", "200,200,200,200,200", "--strengths", "0.3"]
    code, out, err = run(capsys, *argv, "--exponents", "1", "--out", str(out_toml), "--quiet")
    assert code == 1, err
    assert not out_toml.exists()
    report = tmp_path / "tuned.toml.report.txt"
    assert "no setting succeeded" in out
    # A link across the opening's wall is a crash since link crossings are (issue 11, item 2).
    assert "outcomes: 1 crash; most common failure: crash at step" in out
    assert "outcomes: 1 crash" in report.read_text()
    (line,) = err.splitlines()
    assert line.startswith("armbox: error: no field setting made the design succeed")
    assert f"{out_toml} was not written" in line
    assert str(report) in line


def test_calibrate_names_what_it_wrote(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out_toml = tmp_path / "tuned.toml"
    argv = ["calibrate", "figure7", "--strengths", "0.3", "--exponents", "1", "--quiet"]
    code, out, err = run(capsys, *argv, "--out", str(out_toml))
    assert code == 0, err
    assert f"scene: {out_toml}" in out
    assert f"report: {out_toml}.report.txt" in out
    code, _, err = run(capsys, *argv, "--out", str(tmp_path / "nodir" / "t.toml"))
    assert_one_line_error(code, err, "nodir")


# --------------------------------------------------------------------------- as a program


def program() -> tuple[list[str], dict[str, str]]:
    """The ``armbox`` console script (or ``python -m agents.cli``) and its environment."""
    script = shutil.which("armbox", path=str(Path(sys.executable).parent))
    prog = [script] if script else [sys.executable, "-m", "agents.cli"]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    return prog, env


def test_subprocess_end_to_end(tmp_path: Path) -> None:
    """``python -m agents.cli`` (what the ``armbox`` script runs): search, export, error."""
    prog, env = program()

    def armbox(*argv: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [*prog, *argv], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240
        )

    db = tmp_path / "sub.sqlite"
    done = armbox(
        "search", "example1", "--budget", "8", "--workers", "1", "--db", str(db), "--quiet"
    )
    assert done.returncode == 0, done.stderr
    assert "8 designs tested" in done.stdout
    assert (tmp_path / "sub-example1-run1.csv").exists()
    done = armbox("export", str(db), "--format", "csv")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("#,L1 (cm)")
    done = armbox("show", "example1", "--design", "1,x")
    assert done.returncode == 2
    assert len(done.stderr.splitlines()) == 1
    assert done.stderr.startswith("armbox: error:")


@pytest.mark.parametrize(
    "argv", [["scenes"], ["show", "example1", "--out", "x.png"]], ids=["scenes", "show"]
)
def test_closed_pipe_ends_quietly(tmp_path: Path, argv: list[str]) -> None:
    """The reader of stdout is gone before the first write: status 141, nothing on stderr."""
    prog, env = program()
    proc = subprocess.Popen(
        [*prog, *argv], cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None
    assert proc.stderr is not None
    proc.stdout.close()  # long before the program has imported numpy, let alone printed
    err = proc.stderr.read().decode()
    code = proc.wait(timeout=240)
    assert "Traceback" not in err, err
    assert "BrokenPipeError" not in err, err
    assert err == ""
    assert code == 141


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
@pytest.mark.parametrize("command", ["scenes", "show example1 --out x.png"])
def test_piped_into_head(tmp_path: Path, command: str) -> None:
    """``armbox scenes | head -1`` prints one line and no ``BrokenPipeError`` traceback."""
    prog, env = program()
    # Unbuffered, each line is written as printed: the later ones meet the closed pipe.
    env["PYTHONUNBUFFERED"] = "1"
    line = f"{shlex.join(prog)} {command} | head -1"
    done = subprocess.run(
        ["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert len(done.stdout.splitlines()) == 1


# --------------------------------------------------------------------------- RL agents

TINY_PPO = """\
["ArmBox-v0"]
n_timesteps = 128
n_envs = 2
n_steps = 32
batch_size = 32
n_epochs = 2
env_kwargs = { scene = "figure7" }
policy_kwargs = { net_arch = [16] }
"""


@pytest.fixture
def tiny_config(tmp_path: Path) -> Path:
    path = tmp_path / "ppo.toml"
    path.write_text(TINY_PPO)
    return path


def test_train_then_evaluate(capsys: pytest.CaptureFixture[str], tmp_path: Path, tiny_config):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "agent"
    argv = ["train", "ArmBox-v0", "--config", str(tiny_config), "--seed", "2", "--out", str(out)]
    code, stdout, err = run(capsys, *argv, "--timesteps", "96", "--quiet")
    assert code == 0, err
    assert "training ppo on ArmBox-v0" in stdout
    assert "trained 128 steps" in stdout  # 96 rounded up to one 2 x 32-step rollout
    assert {p.name for p in out.iterdir()} == {"config.json", "model.zip", "monitor"}
    assert '"seed": 2' in (out / "config.json").read_text()

    code, first, err = run(capsys, "evaluate", str(out), "--episodes", "3", "--seed", "7")
    assert code == 0, err
    assert "3 episodes from seed 7" in first
    assert "crashes" in first
    assert "S02" in first
    code, again, _ = run(
        capsys, "evaluate", str(out / "model.zip"), "--episodes", "3", "--seed", "7"
    )
    assert (code, again) == (0, first)  # seeded: the same episodes again
    sampled = [
        run(capsys, "evaluate", str(out), "--episodes", "3", "--seed", "7", "--stochastic")
        for _ in range(2)
    ]
    assert sampled[0] == sampled[1]  # sampling is seeded too
    assert sampled[0][0] == 0
    assert sampled[0][1] != first  # and it is not the mean action


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["train", "Foo-v0"], "unknown env id 'Foo-v0'"),
        (["train", "ArmBox-v0", "--algo", "dqn"], "unknown algo 'dqn'"),
        (["train", "ArmBox-v0", "--algo", "maskable_ppo"], "does not run on ArmBox-v0"),
        (["train", "ArmBox-v0", "--timesteps", "-5"], "--timesteps"),
        (["train", "ArmBox-v0", "--seed", "x"], "--seed"),
        (["train", "ArmBox-v0", "--config", "MISSING.toml"], "does not exist"),
        (["train", "ArmBox-v0", "--config", "BAD.toml"], "malformed TOML"),
        (["train", "ArmBox-v0", "--config", "TINY", "--tensorboard", "TB"], "tensorboard"),
        (["evaluate", "NOWHERE"], "is not a saved agent"),
        (["evaluate", "NOWHERE", "--episodes", "0"], "--episodes"),
    ],
)
def test_rl_bad_arguments_are_one_line_errors(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, tiny_config, argv, needle
) -> None:
    pytest.importorskip("stable_baselines3")
    if "TB" in argv:
        import importlib.util

        if importlib.util.find_spec("tensorboard") is not None:
            pytest.skip("tensorboard is installed")
    (tmp_path / "BAD.toml").write_text('["ArmBox-v0"]\nn_timesteps = [\n')
    names = {
        "MISSING.toml": tmp_path / "missing.toml",
        "BAD.toml": tmp_path / "BAD.toml",
        "TINY": tiny_config,
        "TB": tmp_path / "tb",
        "NOWHERE": tmp_path / "nowhere",
    }
    argv = [str(names.get(a, a)) for a in argv]
    if argv[0] == "train":
        argv += ["--out", str(tmp_path / "never"), "--quiet"]
    code, _, err = run(capsys, *argv)
    assert_one_line_error(code, err, needle)
    assert not (tmp_path / "never").exists()
    assert not (tmp_path / "tb").exists()


@pytest.mark.parametrize("command", [["train", "ArmBox-v0"], ["evaluate", "somewhere"]])
def test_rl_commands_without_the_rl_extra(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, command: list[str]
) -> None:
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import raises ImportError
    code, _, err = run(capsys, *command)
    assert_one_line_error(code, err, "pip install 'armbox[rl]'")


def test_cli_starts_without_torch() -> None:
    code = (
        "import sys; from agents.cli import main; main(['scenes']); "
        "heavy = [m for m in ('torch', 'stable_baselines3') if m in sys.modules]; "
        "assert not heavy, heavy"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert "example1" in done.stdout
