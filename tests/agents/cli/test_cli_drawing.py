"""``armbox import``: a scene file from a drawing, and one-line errors for bad drawings."""

from __future__ import annotations

from pathlib import Path

import pytest

ezdxf = pytest.importorskip("ezdxf")
pytest.importorskip("shapely")
pytest.importorskip("svgelements")

from armbox_gym.scene.toml_io import read_scene  # noqa: E402
from tests.support.cli import run  # noqa: E402


def drawing(path: Path, *, units: int = 4, opening: bool = True, layer: str = "WALLS") -> Path:
    doc = ezdxf.new(units=units)
    msp = doc.modelspace()
    msp.add_lwpolyline(
        [(50, 100), (0, 100), (0, 0), (200, 0), (200, 100), (150, 100)],
        dxfattribs={"layer": layer},
    )
    if opening:
        msp.add_line((50, 100), (150, 100), dxfattribs={"layer": "OPENING"})
    msp.add_point((100, 250), dxfattribs={"layer": "BASE"})
    msp.add_lwpolyline([(170, 20), (30, 20)], dxfattribs={"layer": "TARGET"})
    msp.add_text("note", dxfattribs={"layer": "NOTES"})
    doc.saveas(path)
    return path


def test_import_writes_a_scene_ready_for_setup(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = drawing(tmp_path / "my box.dxf")
    out = tmp_path / "box.toml"
    code, stdout, stderr = run(
        capsys, "import", str(src), "--out", str(out), "--design", "20,20,20,20,20"
    )
    assert code == 0, stderr
    assert "armbox: warning:" in stderr
    assert "not WALLS, OPENING, BASE, TARGET (or poles, region): NOTES (1)" in stderr
    assert "5 walls" in stdout
    assert f"armbox setup {out}" in stdout
    scene = read_scene(out, check_start=False)
    assert scene.name == "my box"
    assert tuple(scene.initial_design) == (20.0,) * 5
    text = out.read_text()
    assert text.startswith("# Imported by `armbox import` from the drawing my box.dxf")
    # no start pose yet: show previews the geometry and says so (setup finds the pose)
    picture = tmp_path / "preview.png"
    code, stdout, stderr = run(capsys, "show", str(out), "--out", str(picture))
    assert code == 0, stderr
    assert "no start pose" in stdout
    assert f"armbox setup {out}" in stdout
    assert picture.stat().st_size > 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{dir}/nothing.dxf"], "no such file"),
        (["{unitless}"], "no unit"),
        (["{plain}", "--tolerance", "0"], "--tolerance: must be a number of cm > 0"),
        (["{plain}", "--tolerance", "x"], "--tolerance: expected a number of cm"),
        (["{plain}", "--units", "yd"], "invalid choice"),
        (["{plain}", "--out", "{dir}/no/such/x.toml"], "does not exist"),
        (["{plain}", "--out", "{dir}/other.dxf"], "refusing to write the scene over a drawing"),
        (["{plain}", "--layer-base", "WALLS"], "each role needs its own layer"),
        (["{noopening}"], "no opening"),
        (["{plain}", "--layer-walls", "BODY"], "no walls"),
        (["{plain}", "--design", "1,1"], "unreachable"),
    ],
)
def test_import_errors_are_one_line(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = {
        "dir": str(tmp_path),
        "plain": str(drawing(tmp_path / "plain.dxf")),
        "unitless": str(drawing(tmp_path / "unitless.dxf", units=0)),
        "noopening": str(drawing(tmp_path / "noopening.dxf", opening=False)),
    }
    argv = ["import", *(a.format(**files) for a in args)]
    if "--out" not in args:
        argv += ["--out", str(tmp_path / "out.toml")]
    code, _, stderr = run(capsys, *argv)
    assert code == 2
    errors = [line for line in stderr.splitlines() if line.startswith("armbox: error:")]
    assert len(errors) == 1, stderr
    assert message in errors[0], stderr
    assert "Traceback" not in stderr
