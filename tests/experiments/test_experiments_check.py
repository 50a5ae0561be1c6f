"""Results that come from the code: the dirty-tree refusal, --check and --record-check."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from experiments import common
from experiments.common import (
    CHECK_FILE,
    DirtyTreeError,
    Output,
    check_experiment,
    compare_summaries,
    experiment_parser,
)
from tests.support.quick_runs import ROOT


@pytest.fixture
def dirty(monkeypatch: pytest.MonkeyPatch) -> None:
    """A checkout whose tracked files differ from the commit."""

    def fake_git(*args: str) -> str | None:
        if args[0] == "status":
            return " M armbox_gym/envs/arm_box.py\n M README.md\n"
        return "0" * 40 + "\n"

    monkeypatch.setattr(common, "_git", fake_git)


def test_a_full_run_refuses_a_dirty_tree(dirty: None, tmp_path: Path) -> None:
    with pytest.raises(DirtyTreeError, match=r"uncommitted changes \(armbox_gym/envs/arm_box"):
        Output("x", tmp_path / "full")
    assert not (tmp_path / "full").exists()  # refused before anything is written
    Output("x", tmp_path / "quick", quick=True)  # quick runs (the tests') are not committed
    out = Output("x", tmp_path / "allowed", allow_dirty=True)
    config = json.loads(out.save_config({}, argv=[]).read_text())
    assert config["git_dirty"] is True


def test_the_parser_refuses_before_the_run(
    dirty: None, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    parser = experiment_parser("x", "An experiment.")
    with pytest.raises(SystemExit) as stop:
        parser.parse_args([])
    assert stop.value.code == 2
    assert "--allow-dirty" in capsys.readouterr().err
    assert parser.parse_args(["--quick"]).quick
    args = parser.parse_args(["--allow-dirty", "--out", str(tmp_path)])
    assert Output.from_args("x", args).quick is False


def test_a_clean_tree_runs(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(common, "_git", lambda *args: "" if args[0] == "status" else None)
    assert experiment_parser("x", None).parse_args([]).quick is False
    Output("x", tmp_path)


def test_compare_summaries() -> None:
    want = {"a": 1, "b": [1.0, "x", None], "c": {"train_seconds": 5.0, "ok": True}}
    assert compare_summaries(json.loads(json.dumps(want)), want) == []
    got = {"a": 2, "b": [1.0 + 1e-12, "y", None], "c": {"train_seconds": 9.0, "ok": 1}}
    assert compare_summaries(got, want) == [
        "a: 2, committed 1",
        "b[1]: 'y', committed 'x'",
        "c.ok: 1, committed True",  # a bool is no number here
    ]
    assert compare_summaries({"a": 1}, {"b": 1}) == [
        "a: 1, not committed",
        "b: missing, committed 1",
    ]
    assert compare_summaries([1], [1, 2]) == [": 1 entries, committed 2"]
    assert compare_summaries(1.0, 1.001) == [": 1.0, committed 1.001"]


def fake_run(outputs: dict[str, Any], calls: list[list[str]]) -> Any:
    """A stand-in for the script's subprocess: writes ``outputs`` into its --out folder."""

    def run(command: list[str], **_kwargs: Any) -> subprocess.CompletedProcess[str]:
        calls.append(command)
        out = Path(command[command.index("--out") + 1])
        (out / "config.json").write_text("{}")
        for name, data in outputs.items():
            (out / name).write_text(json.dumps(data))
        return subprocess.CompletedProcess(command, 0)

    return run


def test_record_then_check(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(common, "_git", lambda *args: "" if args[0] == "status" else "abc\n")
    calls: list[list[str]] = []
    summary = {"summary.json": {"successes": 10, "seconds": 1.5}}
    monkeypatch.setattr(common.subprocess, "run", fake_run(summary, calls))
    argv = ["--out", str(tmp_path), "--budget", "40"]
    assert check_experiment("demo", [*argv, "--quick"], record=True) == 0
    record = json.loads((tmp_path / CHECK_FILE).read_text())
    assert record["args"] == ["--budget", "40"]
    assert record["git_commit"] == "abc"
    assert record["outputs"] == summary  # config.json is no summary
    assert calls[0][2:5] == ["experiments.demo", "--quick", "--out"]
    assert calls[0][-2:] == ["--budget", "40"]
    # the check reruns with the recorded arguments; wall-clock seconds do not count
    calls.clear()
    monkeypatch.setattr(
        common.subprocess, "run", fake_run({"summary.json": {"successes": 10, "seconds": 9}}, calls)
    )
    assert check_experiment("demo", ["--out", str(tmp_path)]) == 0
    assert calls[0][-2:] == ["--budget", "40"]
    monkeypatch.setattr(
        common.subprocess, "run", fake_run({"summary.json": {"successes": 9}}, calls)
    )
    assert check_experiment("demo", ["--out", str(tmp_path)]) == 1
    assert "summary.json.successes: 9, committed 10" in capsys.readouterr().err
    assert check_experiment("demo", ["--out", str(tmp_path / "none")]) == 2


def test_recording_refuses_a_dirty_tree(dirty: None, tmp_path: Path) -> None:
    with pytest.raises(DirtyTreeError):
        check_experiment("demo", ["--out", str(tmp_path)], record=True)


@pytest.mark.slow
def test_check_of_a_real_script(tmp_path: Path) -> None:
    """``--record-check`` then ``--check`` of example_search_1: the quick run is reproducible."""

    def run(*flags: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "experiments.example_search_1", *flags]
        command += ["--out", str(tmp_path)]
        return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False)

    assert run("--record-check", "--allow-dirty").returncode == 0
    done = run("--check")
    assert done.returncode == 0, done.stderr
    assert "equals" in done.stdout


def test_a_recorded_command_line_is_not_compared() -> None:
    # benchmark_rl records its command, whose --out is the check's temporary folder
    want = {"command": "python -m experiments.x --quick --out /tmp/a", "n": 1}
    assert common.compare_summaries({**want, "command": "... --out /tmp/b"}, want) == []
    assert common.compare_summaries({**want, "n": 2}, want) == ["n: 2, committed 1"]


def test_seconds_inside_a_text_are_masked_and_the_rest_compared() -> None:
    want = {"diagnosis": "path found: 40 poses, in 1.45 s / 306 samples"}
    assert (
        common.compare_summaries(
            {"diagnosis": "path found: 40 poses, in 1.47 s / 306 samples"}, want
        )
        == []
    )
    assert common.compare_summaries(
        {"diagnosis": "path found: 41 poses, in 1.45 s / 306 samples"}, want
    )
    assert common.compare_summaries(
        {"diagnosis": "path found: 40 poses, in 1.45 s / 307 samples"}, want
    )
