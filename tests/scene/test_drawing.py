"""Importing DXF and SVG drawings as scenes: round trips of every scene, geometry, bad drawings.

References are independent of the importer: the drawings are written by ezdxf's entity API or
by hand (tests/support/drawing_writers.py), geometry is checked with a plain point-to-segment
distance written here, and curves against their closed forms (a chord's sagitta r (1 - cos(a/2))).
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ezdxf")
pytest.importorskip("svgelements")
pytest.importorskip("shapely")

import ezdxf  # noqa: E402

from armbox_gym.scene import import_drawing  # noqa: E402
from armbox_gym.scene.drawing import (  # noqa: E402
    DrawingError,
    DrawingWarning,
    Layers,
    drawing_toml,
    read_drawing,
)
from armbox_gym.scene.model import Scene  # noqa: E402
from armbox_gym.scene.toml_io import load_scene_bytes, read_scene  # noqa: E402
from tests.support.drawing_writers import attractor_poles, write_dxf, write_svg  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENE_FILES = sorted((ROOT / "armbox_gym" / "scene" / "shipped").glob("*.toml")) + sorted(
    (ROOT / "experiments" / "scenes").glob("*.toml")
)


def seg_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) distance of each point p to the union of segments a[i] -> b[i] (plain reference)."""
    d = b - a
    t = np.einsum("kij,ij->ki", p[:, None, :] - a[None], d) / np.einsum("ij,ij->i", d, d)
    foot = a[None] + np.clip(t, 0.0, 1.0)[..., None] * d[None]
    return np.hypot(*(p[:, None, :] - foot).transpose(2, 0, 1)).min(axis=1)


def wall_arrays(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    return np.array([w.a for w in scene.walls]), np.array([w.b for w in scene.walls])


def assert_same_walls(got: Scene, want: Scene, shift: np.ndarray, tol: float = 1e-6) -> None:
    """The two wall sets cover the same points: ends and midpoints within tol, equal length."""
    ga, gb = wall_arrays(got)
    wa, wb = wall_arrays(want)
    wa, wb = wa - shift, wb - shift
    for (pa, pb), (qa, qb) in (((ga, gb), (wa, wb)), ((wa, wb), (ga, gb))):
        probe = np.vstack([pa, pb, 0.5 * (pa + pb), 0.25 * pa + 0.75 * pb])
        assert seg_distance(probe, qa, qb).max() <= tol
    length = lambda a, b: float(np.hypot(*(b - a).T).sum())  # noqa: E731
    assert length(ga, gb) == pytest.approx(length(wa, wb), abs=tol)


def assert_round_trip(got: Scene, want: Scene, shift: np.ndarray) -> None:
    assert_same_walls(got, want, shift)
    assert got.gate is not None
    assert want.gate is not None
    np.testing.assert_allclose(got.gate, want.gate - shift, atol=1e-6)
    np.testing.assert_allclose(got.base, want.base - shift, atol=1e-6)
    np.testing.assert_allclose(got.target.path, want.target.path - shift, atol=1e-6)
    np.testing.assert_allclose(got.target.region, want.target.region - shift, atol=1e-6)
    poles = [p.pole for p in got.primitives if p.kind == "attractor"]
    np.testing.assert_allclose(
        np.reshape(poles, (-1, 2)), np.reshape(attractor_poles(want), (-1, 2)) - shift, atol=1e-6
    )
    assert got.primitives[0].kind == "opening"
    assert dict(got.primitives[0].spec)["stub"] == 0.0  # the stubs are the drawn walls
    assert tuple(got.initial_design) == tuple(want.initial_design)


@pytest.mark.parametrize("scene_file", SCENE_FILES, ids=lambda p: p.stem)
def test_dxf_round_trip_of_every_scene(scene_file: Path, tmp_path: Path) -> None:
    want = read_scene(scene_file, check_start=False)
    dxf = write_dxf(want, tmp_path / f"{want.name}.dxf", units=4, scale=10.0)  # in mm
    if want.gate is None:  # figure7: a wall, no enclosure; an import needs the opening
        with pytest.raises(DrawingError, match="no opening: draw one line across the gap"):
            import_drawing(dxf, design=want.initial_design)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean drawing warns of nothing
        got = import_drawing(dxf, design=want.initial_design)
    assert got.name == want.name
    assert_round_trip(got, want, np.zeros(2))


@pytest.mark.parametrize("scene_file", SCENE_FILES, ids=lambda p: p.stem)
def test_svg_round_trip_of_every_scene(scene_file: Path, tmp_path: Path) -> None:
    want = read_scene(scene_file, check_start=False)
    svg, origin = write_svg(want, tmp_path / f"{want.name}.svg")
    if want.gate is None:
        with pytest.raises(DrawingError, match="no opening"):
            import_drawing(svg, design=want.initial_design)
        return
    imported = read_drawing(svg, design=want.initial_design)
    assert any("(no layer) (1)" in w for w in imported.warnings)  # the note, listed, ignored
    assert_round_trip(imported.scene, want, origin)


def test_written_scene_reads_back_equal_without_a_start_pose(tmp_path: Path) -> None:
    want = read_scene(SCENE_FILES[0], check_start=False)
    imported = read_drawing(write_dxf(want, tmp_path / "s.dxf"), design=want.initial_design)
    text = drawing_toml(imported)
    assert "initial_angles" not in text.replace("# ", "")
    assert "s.dxf" in text.splitlines()[0]
    assert "walls WALLS, opening OPENING" in text
    back = load_scene_bytes(text.encode(), check_start=False)
    assert back == imported.scene
    with pytest.raises(ValueError, match="initial_angles"):
        load_scene_bytes(text.encode())  # no start pose: `armbox show` needs `setup` first


# ------------------------------------------------------------------------- DXF geometry


def new_doc(units: int = 4) -> ezdxf.document.Drawing:
    return ezdxf.new(units=units)


def box(msp: object, *, layer: str = "WALLS") -> None:
    """A 200 x 100 mm box open at the top between x = 50 and 150, drawn as CAD users do."""
    msp.add_lwpolyline(  # type: ignore[attr-defined]
        [(50, 100), (0, 100), (0, 0), (200, 0), (200, 100), (150, 100)],
        dxfattribs={"layer": layer},
    )


def finish(msp: object, *, base: bool = True, target: bool = True, opening: bool = True) -> None:
    if opening:
        msp.add_line((50, 100), (150, 100), dxfattribs={"layer": "OPENING"})  # type: ignore[attr-defined]
    if base:
        msp.add_circle((100, 250), 3, dxfattribs={"layer": "BASE"})  # type: ignore[attr-defined]
    if target:
        msp.add_lwpolyline([(30, 80), (45, 80)], dxfattribs={"layer": "TARGET"})  # type: ignore[attr-defined]


def imported(doc: ezdxf.document.Drawing, tmp_path: Path, **kw: object) -> Scene:
    path = tmp_path / "d.dxf"
    doc.saveas(path)
    return import_drawing(path, **kw)  # type: ignore[arg-type]


def test_units_from_insunits_and_override(tmp_path: Path) -> None:
    for code, cm in ((4, 0.1), (5, 1.0), (6, 100.0), (1, 2.54), (2, 30.48)):
        doc = new_doc(code)
        box(doc.modelspace())
        finish(doc.modelspace())
        s = imported(doc, tmp_path)
        np.testing.assert_allclose(s.base, np.array([100.0, 250.0]) * cm, rtol=1e-12)
        assert s.gate is not None
        np.testing.assert_allclose(s.gate, np.array([[50.0, 100], [150, 100]]) * cm, rtol=1e-12)
    doc = new_doc(0)
    box(doc.modelspace())
    finish(doc.modelspace())
    with pytest.raises(DrawingError, match="no unit.*--units"):
        imported(doc, tmp_path)
    s = imported(doc, tmp_path, units="in", design=[1000.0])
    np.testing.assert_allclose(s.base, [254.0, 635.0])


def test_opening_drawn_over_a_closed_outline_cuts_the_gap(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    msp.add_lwpolyline(
        [(0, 0), (200, 0), (200, 100), (0, 100)], close=True, dxfattribs={"layer": "WALLS"}
    )
    finish(msp)
    s = imported(doc, tmp_path)
    a, b = wall_arrays(s)
    assert len(a) == 5  # the top edge in two pieces, either side of the gap
    gap_mid = np.array([[10.0, 10.0], [7.0, 10.0], [13.0, 10.0]])
    assert seg_distance(gap_mid, a, b).min() > 1.9  # nothing left in the gap but its ends
    assert seg_distance(np.array([[4.99, 10.0], [15.01, 10.0]]), a, b).max() < 1e-9


def test_arcs_circles_and_bulges_are_chords_within_the_tolerance(tmp_path: Path) -> None:
    doc2 = new_doc()
    m2 = doc2.modelspace()
    box(m2)
    finish(m2)
    m2.add_circle((100, 50), 20, dxfattribs={"layer": "WALLS"})
    # a semicircular pocket in the right wall drawn with a bulge of 1 (180 degrees)
    m2.add_lwpolyline(
        [(170, 30, 0, 0, 1.0), (170, 70)], format="xyseb", dxfattribs={"layer": "WALLS"}
    )
    for tol in (0.1, 0.01):
        s = imported(doc2, tmp_path, tolerance=tol)
        a, b = wall_arrays(s)
        for centre, r in (((10.0, 5.0), 2.0), ((17.0, 5.0), 2.0)):
            c = np.array(centre)
            on = np.abs(np.hypot(*(a - c).T) - r) < 1e-9
            on &= np.abs(np.hypot(*(b - c).T) - r) < 1e-9
            assert on.sum() >= 3
            mid = 0.5 * (a[on] + b[on])
            sagitta = r - np.hypot(*(mid - c).T)
            assert sagitta.max() <= tol + 1e-12  # every chord within the tolerance
            assert sagitta.max() > 0.0


@pytest.mark.parametrize("bulge", [1.0, -1.0])
def test_a_bulge_inside_a_polyline_keeps_the_chain_joined(bulge: float, tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    msp.add_lwpolyline(  # the right wall with a semicircular pocket, one way or the other
        [
            (50, 100, 0, 0, 0),
            (0, 100, 0, 0, 0),
            (0, 0, 0, 0, 0),
            (200, 0, 0, 0, 0),
            (200, 30, 0, 0, bulge),
            (200, 70, 0, 0, 0),
            (200, 100, 0, 0, 0),
            (150, 100, 0, 0, 0),
        ],
        format="xyseb",
        dxfattribs={"layer": "WALLS"},
    )
    finish(msp)
    s = imported(doc, tmp_path)
    a, b = wall_arrays(s)
    ends = np.vstack([a, b])
    _, counts = np.unique(np.round(ends, 9), axis=0, return_counts=True)
    assert sorted(counts.tolist())[:3] == [1, 1, 2]  # two loose ends: the gap's, nothing else
    pocket = np.hypot(*(ends - [20.0, 5.0]).T)
    on = np.abs(pocket - 2.0) < 1e-9
    assert on.sum() >= 6
    assert np.all(ends[on, 0] >= 20.0 - 1e-9) == (bulge > 0)


def test_blocks_are_resolved_with_layer_zero_taking_the_inserts_layer(tmp_path: Path) -> None:
    doc = new_doc()
    blk = doc.blocks.new("STRINGER")
    blk.add_line((0, 0), (20, 0))  # layer 0: takes the INSERT's layer
    blk.add_line((20, 0), (20, 10), dxfattribs={"layer": "WALLS"})
    blk.add_line((0, 0), (0, 5), dxfattribs={"layer": "NOTES"})
    msp = doc.modelspace()
    box(msp)
    finish(msp)
    msp.add_blockref("STRINGER", (100, 0), dxfattribs={"layer": "WALLS", "rotation": 90})
    path = tmp_path / "b.dxf"
    doc.saveas(path)
    with pytest.warns(DrawingWarning, match=r"NOTES \(1\)"):
        s = import_drawing(path)
    a, b = wall_arrays(s)
    # rotated 90 degrees about (100, 0) mm: (0,0)-(20,0) -> (100,0)-(100,20); (20,10) -> (90,20)
    probe = np.array([[10.0, 0.0], [10.0, 2.0], [9.0, 2.0], [10.0, 1.0], [9.5, 2.0]])
    assert seg_distance(probe, a, b).max() < 1e-9


def test_spline_is_flattened(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    box(msp)
    finish(msp)
    msp.add_spline([(170, 10), (185, 40), (170, 70), (185, 90)], dxfattribs={"layer": "WALLS"})
    s = imported(doc, tmp_path)
    a, b = wall_arrays(s)
    assert seg_distance(np.array([[17.0, 1.0], [18.5, 9.0]]), a, b).max() < 1e-6
    assert len(a) > 8


def test_snapping_joins_ends_within_the_tolerance_and_drops_duplicates(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    w = {"layer": "WALLS"}
    msp.add_line((50, 100), (0, 100), dxfattribs=w)
    msp.add_line((0.4, 100.3), (0, 0), dxfattribs=w)  # 0.5 mm off the corner
    msp.add_line((0, 0), (200, 0), dxfattribs=w)
    msp.add_line((200, 0), (0, 0), dxfattribs=w)  # drawn twice, backwards
    msp.add_line((200, 0), (200, 100), dxfattribs=w)
    msp.add_line((200, 100), (150, 100), dxfattribs=w)
    msp.add_line((150, 100), (150, 100), dxfattribs=w)  # zero length
    finish(msp)
    path = tmp_path / "s.dxf"
    doc.saveas(path)
    r = read_drawing(path, tolerance=0.1)
    a, b = wall_arrays(r.scene)
    assert len(a) == 5
    assert "1 zero-length" in r.summary[1]
    assert "1 duplicates" in r.summary[1]
    ends = np.vstack([a, b])
    assert np.hypot(*(ends - [0.0, 10.0]).T).min() == 0.0  # the corner is the first-drawn end
    with pytest.raises(DrawingError, match="cross"):  # 0.5 mm overshoot, not snapped at 0.01
        read_drawing(path, tolerance=0.01)


def test_collinear_pieces_merge_and_ten_thousand_tiny_segments_are_fast(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    w = {"layer": "WALLS"}
    xs = np.linspace(0, 200, 10_001)
    for x0, x1 in zip(xs[:-1], xs[1:], strict=True):  # the floor as 10,000 separate LINEs
        msp.add_line((x0, 0), (x1, 0), dxfattribs=w)
    msp.add_line((0, 0), (0, 100), dxfattribs=w)
    msp.add_line((0, 100), (50, 100), dxfattribs=w)
    # the right wall as one polyline of 10,000 wiggles 0.01 mm high
    ys = np.linspace(0, 100, 10_001)
    msp.add_lwpolyline(np.column_stack([200 + 0.01 * (np.arange(10_001) % 2), ys]), dxfattribs=w)
    msp.add_line((200, 100), (150, 100), dxfattribs=w)
    finish(msp)
    path = tmp_path / "t.dxf"
    doc.saveas(path)
    t0 = time.perf_counter()
    s = import_drawing(path)
    took = time.perf_counter() - t0
    a, b = wall_arrays(s)
    assert len(a) == 5  # floor and wiggly wall each one wall
    assert took < 30.0  # s; most of it ezdxf parsing 10,000 entities (2-7 s on 2 busy cores)
    assert seg_distance(np.array([[20.0, 5.0], [10.0, 0.0]]), a, b).max() <= 0.1


def test_crossings_and_overlaps_are_errors_in_drawing_terms(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    box(msp)
    finish(msp)
    msp.add_line((100, -10), (100, 30), dxfattribs={"layer": "WALLS"})
    with pytest.raises(DrawingError, match=r"walls cross at \(100, 0\) mm: .* and LINE #"):
        imported(doc, tmp_path)
    doc = new_doc()
    msp = doc.modelspace()
    box(msp)
    finish(msp)
    msp.add_line((10, 0), (60, 0), dxfattribs={"layer": "WALLS"})
    with pytest.raises(DrawingError, match=r"overlap from \(10, 0\) mm to \(60, 0\) mm"):
        imported(doc, tmp_path)


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("no walls", "no walls"),
        ("no opening", "no opening"),
        ("opening off the walls", r"opening's end \(50, 130\) mm is not on a wall"),
        ("two bases", "2 shapes on layer BASE"),
        ("two openings", "one opening"),
        ("no target", "no target"),
        ("no base", "no base"),
        ("wall through the gap", "runs through the opening"),
        ("base inside", "base"),
        ("target through a wall", r"wall \d+ is LINE #\w+ on layer WALLS from \(40, 10\) mm"),
    ],
)
def test_bad_drawings_are_one_clear_error(case: str, message: str, tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    if case != "no walls":
        box(msp)
    finish(
        msp,
        base=case not in ("no base", "base inside"),
        target=case != "no target",
        opening=case not in ("no opening", "opening off the walls"),
    )
    if case == "opening off the walls":
        msp.add_line((50, 130), (150, 130), dxfattribs={"layer": "OPENING"})
    if case == "two bases":
        msp.add_point((0, 300), dxfattribs={"layer": "BASE"})
    if case == "two openings":
        msp.add_line((0, 0), (0, 50), dxfattribs={"layer": "OPENING"})
    if case == "wall through the gap":
        msp.add_line((100, 90), (100, 110), dxfattribs={"layer": "WALLS"})
    if case == "target through a wall":
        msp.add_line((40, 10), (40, 95), dxfattribs={"layer": "WALLS"})
    if case == "base inside":
        msp.add_point((100, 50), dxfattribs={"layer": "BASE"})
    with pytest.raises(DrawingError, match=message):
        imported(doc, tmp_path)


def test_unsupported_and_unmapped_shapes_are_listed_and_ignored(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    box(msp)
    finish(msp)
    msp.add_text("door", dxfattribs={"layer": "WALLS"})
    msp.add_line((0, 0), (10, 10), dxfattribs={"layer": "DIMS"})
    path = tmp_path / "u.dxf"
    doc.saveas(path)
    r = read_drawing(path)
    text = " ".join(r.warnings)
    assert "TEXT on layer WALLS (1)" in text
    assert "DIMS (1)" in text
    assert len(r.scene.walls) == 5


def test_renamed_layers_and_poles(tmp_path: Path) -> None:
    doc = new_doc()
    msp = doc.modelspace()
    box(msp, layer="Body")
    finish(msp)
    msp.add_point((100, 60), dxfattribs={"layer": "POLES"})
    msp.add_circle((60, 40), 2, dxfattribs={"layer": "POLES"})
    s = imported(doc, tmp_path, layers=Layers(walls="body"))
    assert [p.kind for p in s.primitives].count("attractor") == 2
    np.testing.assert_allclose(s.route[1:], [[10.0, 6.0], [6.0, 4.0]])
    assert s.max_steps >= 600
    assert s.fields.thickness == pytest.approx(10.0 / 4)


# ------------------------------------------------------------------------------- SVG


SVG_HEAD = (
    '<svg xmlns="http://www.w3.org/2000/svg" '
    'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" {size}>'
)


def svg_box(size: str, body: str) -> str:
    return (
        SVG_HEAD.format(size=size)
        + '<g inkscape:label="WALLS" transform="translate(10,20) scale(2)">'
        '<path d="M 25 40 L 0 40 L 0 90 L 100 90 L 100 40 L 75 40"/>'
        '<rect x="40" y="60" width="20" height="10"/>'
        '<ellipse cx="80" cy="70" rx="6" ry="4"/></g>'
        '<line id="OPENING" x1="60" y1="100" x2="160" y2="100"/>'
        '<circle class="BASE" cx="110" cy="20" r="2"/>'
        '<path id="TARGET" d="M 20 170 A 10 10 0 0 0 40 170 L 60 170"/>' + body + "</svg>"
    )


def test_svg_units_transforms_and_y_up(tmp_path: Path) -> None:
    path = tmp_path / "b.svg"
    path.write_text(svg_box('width="200mm" height="200mm" viewBox="0 0 200 200"', ""))
    s = import_drawing(path)
    # user (x, y) in mm, y down, page 200 high -> scene (x, 200 - y) / 10 cm
    assert s.gate is not None
    np.testing.assert_allclose(s.gate, [[6.0, 10.0], [16.0, 10.0]], atol=1e-9)
    np.testing.assert_allclose(s.base, [11.0, 18.0], atol=1e-9)
    a, b = wall_arrays(s)
    # the group's translate(10,20) scale(2): the rect (40,60)-(60,70) -> (90,140)-(130,160) mm
    rect = np.array([[9.0, 6.0], [13.0, 6.0], [13.0, 4.0], [9.0, 4.0], [11.0, 6.0]])
    assert seg_distance(rect, a, b).max() < 1e-9
    # the ellipse -> centre (170, 160) mm, semi-axes 12 x 8 mm: its vertices on it
    c, e = np.array([17.0, 4.0]), np.array([1.2, 0.8])
    v = np.vstack([a, b])
    on = np.abs(np.hypot(*((v - c) / e).T) - 1.0) < 1e-9
    assert on.sum() >= 8
    # the target's arc (a half circle of r 1 cm from (2, 3) to (4, 3) cm) then a line
    path_pts = s.target.path
    np.testing.assert_allclose(path_pts[0], [2.0, 3.0], atol=1e-9)
    np.testing.assert_allclose(path_pts[-1], [6.0, 3.0], atol=1e-9)
    r = np.hypot(*(path_pts[:-1] - [3.0, 3.0]).T)
    np.testing.assert_allclose(r, 1.0, atol=1e-9)  # its points on the arc
    assert np.abs(path_pts[:, 1] - 3.0).max() == pytest.approx(1.0, abs=0.01)
    same_in_inches = tmp_path / "i.svg"
    same_in_inches.write_text(
        svg_box(f'width="{200 / 25.4!r}in" height="{200 / 25.4!r}in" viewBox="0 0 200 200"', "")
    )
    s2 = import_drawing(same_in_inches)
    assert_same_walls(s2, s, np.zeros(2), tol=1e-9)


def test_svg_without_units_needs_units(tmp_path: Path) -> None:
    path = tmp_path / "n.svg"
    path.write_text(svg_box('width="200" height="200" viewBox="0 0 200 200"', ""))
    with pytest.raises(DrawingError, match="no unit.*--units"):
        import_drawing(path)
    s = import_drawing(path, units="mm")
    np.testing.assert_allclose(s.base, [11.0, 18.0], atol=1e-9)


def test_svg_unsupported_and_unmapped(tmp_path: Path) -> None:
    path = tmp_path / "x.svg"
    body = '<text x="1" y="1">hi</text><line id="dim1" x1="0" y1="0" x2="5" y2="5"/>'
    path.write_text(svg_box('width="200mm" height="200mm" viewBox="0 0 200 200"', body))
    r = read_drawing(path)
    assert any("(no layer) (1)" in w for w in r.warnings)  # the <text>
    assert any("dim1 (1)" in w for w in r.warnings)


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(DrawingError, match=r"\.stl"):
        import_drawing(tmp_path / "a.stl")
    with pytest.raises(DrawingError, match="no such file"):
        import_drawing(tmp_path / "a.dxf")
    (tmp_path / "bad.dxf").write_text("not a dxf")
    with pytest.raises(DrawingError, match="not a readable DXF"):
        import_drawing(tmp_path / "bad.dxf")
    (tmp_path / "bad.svg").write_text("<svg")
    with pytest.raises(DrawingError, match="not a readable SVG"):
        import_drawing(tmp_path / "bad.svg")
    with pytest.raises(DrawingError, match="tolerance"):
        import_drawing(tmp_path / "bad.svg", tolerance=0.0)


# ------------------------------------------------------------- the realistic drawings


@pytest.mark.parametrize("name", ["car_door", "wing_box_bay"])
def test_committed_drawings_are_what_the_script_writes(name: str, tmp_path: Path) -> None:
    from experiments.drawings.make_drawings import DRAWINGS

    committed = ROOT / "experiments" / "drawings" / f"{name}.dxf"
    assert committed.stat().st_size < 40_000
    fresh = DRAWINGS[name](tmp_path / f"{name}.dxf")
    with pytest.warns(DrawingWarning, match="NOTES"):  # the title, listed and ignored
        want = import_drawing(committed)
    with pytest.warns(DrawingWarning, match="NOTES"):
        got = import_drawing(fresh, units="mm")
    assert_same_walls(got, want, np.zeros(2), tol=1e-9)
    assert got.gate is not None
    assert want.gate is not None
    np.testing.assert_allclose(got.gate, want.gate)
    assert len(want.walls) > 30  # arcs, fillets, blocks: more than the hand-written scenes
    assert doc_layers(committed) >= {"WALLS", "OPENING", "BASE", "TARGET", "NOTES"}


def doc_layers(path: Path) -> set[str]:
    return {layer.dxf.name for layer in ezdxf.readfile(str(path)).layers}
