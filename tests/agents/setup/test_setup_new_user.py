"""Two enclosures written as a new user would (issue 24), set up end to end on the command line.

``cupboard``: the first design reaches the target in a straight line, so the file loads, but
not by the way in (up through the door); the set-up's fallback finds that longer links work,
writes them and says so. ``vault``: a 5 cm bore no arm of link radius 1.5 cm passes (with
d_abort 2 cm); nothing works, the best attempt is written marked unsolved, and ``armbox
search`` runs on it with one warning. The planner gets a sample budget (deterministic).
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

import agents.cli.setup as cli_setup
from agents.cli import main
from agents.setup import SetupSettings
from armbox_gym.core.types import Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.evaluation import evaluate_design

DATA = Path(__file__).resolve().parents[2] / "data" / "new_user"

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def deterministic_planner(monkeypatch: pytest.MonkeyPatch) -> None:
    settings = functools.partial(SetupSettings, plan_samples=3000)
    monkeypatch.setattr(cli_setup, "SetupSettings", settings)


def test_a_design_too_short_for_the_way_in_gets_longer_links(tmp_path, capsys) -> None:
    out = tmp_path / "cupboard-setup.toml"
    code = main(["setup", str(DATA / "cupboard.toml"), "--budget", "60", "--quiet",
                 "--out", str(out)])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0, text
    assert "CHANGED: longer links [22.5, 22.5, 22.5, 22.5, 22.5]" in text
    assert "ruled out" not in text
    scene = load_scene(out)
    assert scene.initial_design == (22.5,) * 5
    assert "# CHANGED: longer links" in out.read_text()
    assert evaluate_design(scene, scene.initial_design).outcome is Outcome.SUCCESS


def test_an_impossible_bore_is_written_unsolved_and_searched(tmp_path, capsys) -> None:
    out = tmp_path / "vault-setup.toml"
    code = main(["setup", str(DATA / "vault.toml"), "--budget", "20", "--quiet",
                 "--out", str(out)])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 1
    assert captured.out.count("ruled out by the planner: no path found") == 2
    assert captured.err.startswith("armbox: warning: no setting made the design succeed")
    assert load_scene(out).setup_status.startswith("unsolved: no setting of 20 trials")
    code = main(["search", str(out), "--budget", "5", "--workers", "1", "--quiet",
                 "--db", str(tmp_path / "r.sqlite")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 0, err
    assert err.count("armbox: warning:") == 1
