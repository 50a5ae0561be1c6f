"""The README's promises: its test command is what CI runs, and its API tour runs."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def code_blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_ci_runs_the_readme_test_command() -> None:
    commands = [b.strip() for b in code_blocks("bash")]
    test_cmd = next(c for c in commands if "pytest" in c)
    assert test_cmd in (ROOT / ".ci" / "run").read_text()


def test_readme_main_job_is_a_search_on_a_shipped_scene() -> None:
    from armbox_gym.scene.library import list_scenes

    main_cmd = next(b.strip() for b in code_blocks("bash") if "armbox search" in b)
    scene = main_cmd.split("armbox search", 1)[1].split()[0]
    assert scene in list_scenes()


def test_the_main_jobs_install_holds_what_your_own_enclosure_runs() -> None:
    # issue 24: `armbox setup`, `armbox plan` and `armbox import` work from the first install
    main_cmd = next(b.strip() for b in code_blocks("bash") if "armbox search" in b)
    extras = set(main_cmd.split('pip install -e ".[', 1)[1].split("]", 1)[0].split(","))
    assert {"render", "setup", "plan", "drawing"} <= extras


def test_readme_api_tour_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SDL_VIDEODRIVER", os.environ.get("SDL_VIDEODRIVER", "dummy"))
    (tour,) = code_blocks("python")
    namespace: dict[str, object] = {}
    exec(compile(tour, "README.md", "exec"), namespace)  # noqa: S102 - our own README
    assert (tmp_path / "example1.png").stat().st_size > 0
    assert (tmp_path / "runs.sqlite").exists()
    assert namespace["info"]["outcome"] == "success"
