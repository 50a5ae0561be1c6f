"""``armbox generate`` and ``armbox show``'s preview of a scene without a start pose."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armbox_gym.render.preview import draw_preview, preview_caption
from armbox_gym.scene.generate import generate
from armbox_gym.scene.library import has_start_pose, load_scene
from armbox_gym.scene.toml_io import read_scene
from tests.support.cli import run


def test_generate_writes_the_scene_with_a_header_and_no_start_pose(capsys, tmp_path):
    out = tmp_path / "bay.toml"
    code, stdout, err = run(
        capsys, "generate", "bay", "--seed", "5", "--level", "hard", "--out", str(out)
    )
    assert code == 0, err
    text = out.read_text()
    head = [line for line in text.splitlines() if line.startswith("#")][:2]
    assert "family bay, level hard, seed 5" in head[1]
    assert "armbox generate bay --seed 5 --level hard" in head[0]
    assert "initial_angles" not in text
    scene = read_scene(out, check_start=False)
    assert scene == generate("bay", 5, "hard")
    assert not has_start_pose(scene)
    assert str(out) in stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bay.toml"]  # only --out is written


def test_generate_default_level_is_medium(capsys, tmp_path):
    out = tmp_path / "d.toml"
    assert run(capsys, "generate", "drum", "--seed", "0", "--out", str(out))[0] == 0
    assert read_scene(out, check_start=False).name == "drum_medium_s0"


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["generate", "pipe", "--seed", "1", "--out", "x.toml"], "invalid choice: 'pipe'"),
        (["generate", "duct", "--seed", "-3", "--out", "x.toml"], "--seed"),
        (["generate", "duct", "--seed", "a", "--out", "x.toml"], "--seed"),
        (["generate", "duct", "--out", "x.toml"], "--seed"),
        (["generate", "duct", "--seed", "1"], "--out"),
        (["generate", "duct", "--seed", "1", "--level", "hardest", "--out", "x.toml"], "--level"),
        (["generate", "duct", "--seed", "1", "--out", "nowhere/x.toml"], "does not exist"),
        (["generate", "duct", "--seed", "1", "--out", "x.png"], "expected a .toml file"),
    ],
)
def test_generate_bad_input_is_one_error_line(capsys, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1
    assert err.startswith("armbox: error: ")
    assert needle in err
    assert list(tmp_path.iterdir()) == []


def test_show_previews_a_scene_without_a_start_pose(capsys, tmp_path):
    scene_file = tmp_path / "hatch.toml"
    assert run(capsys, "generate", "hatch", "--seed", "2", "--out", str(scene_file))[0] == 0
    png = tmp_path / "preview.png"
    code, out, err = run(capsys, "show", str(scene_file), "--out", str(png))
    assert code == 0, err
    assert "no start pose yet" in out
    assert f"armbox setup {scene_file}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_show_without_preview_still_evaluates_a_posed_scene(capsys, tmp_path):
    code, out, _ = run(capsys, "show", "figure7", "--out", str(tmp_path / "f.png"))
    assert code == 0
    assert "S02" in out
    assert "no start pose" not in out


def test_show_preview_of_a_posed_scene_draws_the_pose(capsys, tmp_path):
    code, out, _ = run(capsys, "show", "figure7", "--preview", "--out", str(tmp_path / "f.png"))
    assert code == 0
    assert "the file's start pose drawn" in out
    assert "S02" not in out


def test_the_preview_caption_names_the_design_the_reach_and_the_gate():
    scene = load_scene("example1")
    text = preview_caption(scene, (100, 110, 85, 50, 50))
    assert "no start pose yet" in text
    assert "395 cm in all" in text
    gate = scene.gate
    assert f"gate {np.hypot(*(gate[1] - gate[0])):.1f} cm" in text
    assert f"{scene.reach_required():.1f} cm from the base" in text


def _ink(png: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(png) as im:
        return np.asarray(im.convert("L"))


def test_the_preview_draws_the_walls_and_no_arm(tmp_path):
    scene = read_scene_without_pose(tmp_path)
    bare, posed = tmp_path / "bare.png", tmp_path / "posed.png"
    draw_preview(scene, bare)
    draw_preview(scene, posed, start_pose=True)
    a, b = _ink(bare), _ink(posed)
    assert (a < 80).mean() > 0.005  # dark wall strokes are drawn
    assert a.shape[1] == b.shape[1]
    assert not np.array_equal(a, b)


def read_scene_without_pose(tmp_path: Path):
    from armbox_gym.scene.toml_io import scene_to_toml

    path = tmp_path / "s.toml"
    path.write_text(scene_to_toml(generate("duct", 1, "easy"), start_pose=False))
    return read_scene(path, check_start=False)
