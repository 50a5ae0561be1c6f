"""Tests for armbox_gym.scene.model, .parts and the shipped scenes."""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armbox_gym.core.geometry import segments_conflict
from armbox_gym.scene.library import SCENE_DIR, SceneError, list_scenes, load_scene
from armbox_gym.scene.model import Field, Scene
from armbox_gym.scene.toml_io import (
    load_scene_bytes,
    parse_scene,
    read_scene,
    scene_to_toml,
    toml_value,
    write_scene,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHIPPED = ("example1", "unibody", "hyperredundant", "figure7")


def base_dict() -> dict[str, Any]:
    return tomllib.loads((SCENE_DIR / "example1.toml").read_text())


def write(tmp_path: Path, text: str | bytes) -> Path:
    p = tmp_path / "bad.toml"
    if isinstance(text, str):
        text = text.encode()
    p.write_bytes(text)
    return p


def dump(d: dict[str, Any]) -> str:
    """A TOML writer good enough for scene dicts (uses scene_to_toml's value writer)."""
    lines = []
    tables = {}
    for k, v in d.items():
        if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict)):
            tables[k] = v
        else:
            lines.append(f"{k} = {toml_value(v)}")
    for k, v in tables.items():
        for t in v if isinstance(v, list) else [v]:
            lines.append(f"[[{k}]]" if isinstance(v, list) else f"[{k}]")
            lines += [f"{kk} = {toml_value(vv)}" for kk, vv in t.items()]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ shipped scenes


def test_list_scenes_has_the_four() -> None:
    names = list_scenes()
    assert set(SHIPPED) <= set(names)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scene_loads_and_is_sensible(name: str) -> None:
    s = load_scene(name)
    assert s.name == name
    assert s.path == SCENE_DIR / f"{name}.toml"
    assert len(s.source_hash) == 64
    assert len(s.initial_angles) == len(s.initial_design)
    assert s.reach_required() <= s.total_length
    sub = s.target.subgoals()
    assert np.allclose(sub[0], s.target.path[0])
    assert np.allclose(sub[-1], s.target.path[-1])
    if len(sub) > 1:
        steps = np.hypot(*np.diff(sub, axis=0).T)
        assert steps.max() <= s.target.spacing + 1e-9
    assert s.route.shape[1] == 2
    for p in s.primitives:
        if p.holds_target:
            assert p.pole is None
            assert all(w.field.angle_deg == 90.0 for w in p.walls)
    if name != "figure7":
        gate = s.gate
        assert gate is not None
        assert gate.shape == (2, 2)
        # The opening's default pole (first on the route) is beyond the gate, the base is not.
        assert s.beyond_gate(s.route[0])
        assert not s.beyond_gate(s.base)
    else:
        assert s.gate is None
        assert not s.beyond_gate(s.target.path[0])
    assert load_scene(s) is s


@pytest.mark.parametrize("name", SHIPPED)
def test_to_toml_round_trip(name: str) -> None:
    s = load_scene(name)
    again = load_scene_bytes(scene_to_toml(s).encode())
    assert again == s
    assert hash(again) == hash(s)
    assert again.source_hash == s.source_hash
    assert scene_to_toml(again) == scene_to_toml(s)


def test_load_by_path_and_unknown_name(tmp_path: Path) -> None:
    s = load_scene(SCENE_DIR / "figure7.toml")
    assert s.name == "figure7"
    assert load_scene(str(SCENE_DIR / "figure7.toml")) == s
    with pytest.raises(SceneError, match="no shipped scene"):
        load_scene("nope")
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.toml")


def test_replace_and_with_field() -> None:
    s = load_scene("example1")
    t = s.with_field(1, strength=0.9)
    assert t.primitives[1].field.strength == 0.9
    assert all(w.field.strength == 0.9 for w in t.primitives[1].walls)
    assert t != s
    assert t.path is None
    assert t.source_hash != s.source_hash
    assert t.replace(primitives=s.primitives) == s
    moved = s.replace(base=np.array([-50.0, 100.0]))
    assert moved.base.tolist() == [-50.0, 100.0]
    with pytest.raises(SceneError, match="base"):
        s.replace(base=np.array([50.0, 100.0]))


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"max_steps": 123},
        {"initial_design": "scaled"},
        {"fields": "stronger"},
        {"primitives": "one field"},
    ],
    ids=["nothing", "max_steps", "design", "fields", "primitive field"],
)
def test_written_replaced_scene_reads_back_equal(
    tmp_path: Path, name: str, changes: dict[str, Any]
) -> None:
    """read(write(scene.replace(...))) == scene.replace(...), source_hash included."""
    s = load_scene(name)
    kw = dict(changes)
    if kw.get("initial_design") == "scaled":
        kw["initial_design"] = tuple(1.25 * x for x in s.initial_design)
    if kw.get("fields") == "stronger":
        kw["fields"] = Field(s.fields.thickness, s.fields.strength + 0.1, 90.0, 2.0)
    if kw.get("primitives") == "one field":
        kw["primitives"] = s.with_field(len(s.primitives) - 1, strength=0.7).primitives
    r = s.replace(**kw)
    back = read_scene(write_scene(r, tmp_path / "r.toml"))
    assert back == r
    assert back.source_hash == r.source_hash == r.content_hash()
    assert hash(back) == hash(r)
    assert back.path == tmp_path / "r.toml"
    assert r.path is None
    assert (back.source_hash == s.source_hash) == (r == s)


def test_shipped_scene_hash_is_its_content() -> None:
    s = load_scene("example1")
    assert s.source_hash == s.content_hash()
    assert s.replace().source_hash == s.source_hash
    raw = (SCENE_DIR / "example1.toml").read_bytes()
    # comments and layout do not change the identity, content does
    assert load_scene_bytes(b"# a comment\n" + raw).source_hash == s.source_hash
    assert s.replace(max_steps=s.max_steps + 1).source_hash != s.source_hash


def test_replace_rebuilds_walls_and_default_pole() -> None:
    s = load_scene("example1")
    f = dataclasses.replace(s.primitives[1].field, strength=0.9)
    # a Primitive whose field changed but whose walls still hold the old one
    prims = list(s.primitives)
    prims[1] = dataclasses.replace(prims[1], field=f)
    t = s.replace(primitives=tuple(prims))
    assert all(w.field == f for w in t.primitives[1].walls)
    assert t == s.with_field(1, strength=0.9)
    moved = s.replace(base=s.base + np.array([-10.0, 0.0]))
    again = load_scene_bytes(scene_to_toml(moved).encode())
    assert np.array_equal(moved.route, again.route)


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"max_steps": 0}, r"example1 \(modified\): max_steps: must be >= 1"),
        ({"max_steps": 5.0}, r"max_steps: expected an integer"),
        ({"d_abort": math.nan}, r"d_abort: must be finite"),
        ({"initial_angles": np.zeros(3)}, r"initial_angles: need one angle per link \(5\)"),
        ({"initial_design": (40.0, -1.0, 40.0, 40.0, 40.0)}, r"initial_design\[1\]"),
        ({"initial_design": (40.0,) * 11}, r"initial_design: need 1\.\.10 links"),
        ({"initial_design": (1.0,) * 5}, r"unreachable"),
        ({"name": 3}, r"name: expected a string"),
        ({"fields": Field(-1.0, 0.5, 90.0, 1.0)}, r"fields\.thickness: must be > 0"),
        ({"fields": Field(10.0, 0.5, 30.0, 1.0)}, r"fields\.angle_deg: repelling angle"),
        ({"primitives": ()}, r"primitive: expected a non-empty array"),
    ],
)
def test_replace_raises_the_loaders_errors(changes: dict[str, Any], pattern: str) -> None:
    s = load_scene("example1")
    with pytest.raises(SceneError, match=pattern):
        s.replace(**changes)


@pytest.mark.parametrize("name", SHIPPED)
def test_replace_fast_path_equals_a_full_rebuild(name: str) -> None:
    """Changes that keep the geometry skip the wall checks but give the fully rebuilt scene."""
    from armbox_gym.scene.model import rechecked
    from armbox_gym.scene.validation import Checker

    s = load_scene(name)
    for changes in (
        {"initial_angles": s.initial_angles + 0.01},
        {"max_steps": 77, "initial_design": tuple(1.1 * x for x in s.initial_design)},
        {"fields": Field(12.0, 0.4, 45.0, 2.0)},
        {"primitives": s.with_field(0, thickness=7.0, angle_deg=-45.0).primitives},
    ):
        fast = s.replace(**changes)
        full = rechecked(dataclasses.replace(s, **changes), Checker("x"))
        assert fast == full
        assert fast.source_hash == full.source_hash
        assert [w.field for w in fast.walls] == [w.field for w in full.walls]


def test_replace_refuses_unknown_names() -> None:
    with pytest.raises(TypeError):
        load_scene("example1").replace(colour="red")


def test_scene_modules_import_no_private_names_and_model_no_file_code() -> None:
    """scene.model knows nothing of files, and no module imports another's ``_`` names."""
    import ast

    import armbox_gym.scene as pkg

    folder = Path(pkg.__file__).parent
    for src in folder.glob("*.py"):
        tree = ast.parse(src.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                private = [a.name for a in node.names if a.name.startswith("_")]
                assert not private, f"{src.name} imports {private} from {node.module}"
                if src.name in ("model.py", "validation.py"):
                    assert "toml" not in node.module, f"{src.name} imports {node.module}"
            if isinstance(node, ast.Import) and src.name in ("model.py", "validation.py"):
                assert not any("toml" in a.name for a in node.names), src.name


def test_geometry_arrays_are_read_only() -> None:
    s = load_scene("example1")
    with pytest.raises(ValueError):
        s.base[0] = 1.0
    with pytest.raises(ValueError):
        s.walls[0].a[0] = 1.0


def test_example1_layout() -> None:
    s = load_scene("example1")
    kinds = [p.kind for p in s.primitives]
    assert {"opening", "ceiling", "ledge"} <= set(kinds)
    assert len(kinds) >= 4
    ledge = s.primitives[kinds.index("ledge")]
    assert len(ledge.walls) == 3
    # The ledge's two root corners lie on the right wall x = 250 (T-junctions, allowed).
    assert ledge.walls[0].a[0] == 250.0
    assert ledge.walls[2].b[0] == 250.0
    assert s.initial_design == (100.0, 110.0, 75.0, 60.0, 50.0)
    opening = s.primitives[0]
    assert np.allclose(opening.pole, [25.0, 100.0])  # pole_depth inside the gap's middle


def test_field_direction() -> None:
    t, n = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    r = math.sqrt(0.5)
    assert np.allclose(Field(1, 1, 90, 1).direction(t, n), [0, 1])
    assert np.allclose(Field(1, 1, -90, 1).direction(t, n), [0, 1])
    assert np.allclose(Field(1, 1, 0, 1).direction(t, n), [1, 0])
    assert np.allclose(Field(1, 1, 45, 1).direction(t, n), [r, r])
    assert np.allclose(Field(1, 1, -45, 1).direction(t, n), [-r, r])
    many = Field(1, 1, 45, 1).direction(np.tile(t, (3, 1)), np.tile(n, (3, 1)))
    assert many.shape == (3, 2)


def test_segments_conflict() -> None:
    a = np.array
    assert segments_conflict(a([0, 0.0]), a([10, 0.0]), a([5, -5.0]), a([5, 5.0]))  # cross
    assert not segments_conflict(a([0, 0.0]), a([10, 0.0]), a([10, 0.0]), a([10, 5.0]))  # end
    assert not segments_conflict(a([0, 0.0]), a([10, 0.0]), a([5, 0.0]), a([5, 5.0]))  # T
    assert segments_conflict(a([0, 0.0]), a([10, 0.0]), a([5, 0.0]), a([15, 0.0]))  # overlap
    assert not segments_conflict(a([0, 0.0]), a([10, 0.0]), a([10, 0.0]), a([15, 0.0]))
    assert not segments_conflict(a([0, 0.0]), a([10, 0.0]), a([0, 1.0]), a([10, 1.0]))


def test_subgoals_spacing() -> None:
    s = load_scene("example1")
    sub = s.target.subgoals()
    seg = np.hypot(*np.diff(sub, axis=0).T)
    assert np.allclose(seg[:-1], s.target.spacing, atol=1e-9) or seg.max() <= 6.0 + 1e-9


# ------------------------------------------------------------------ malformed files


def _mutated(tmp_path: Path, mutate: Any) -> Path:
    d = base_dict()
    mutate(d)
    return write(tmp_path, dump(d))


CASES: list[tuple[str, Any, str]] = [
    ("missing field", lambda d: d.pop("d_abort"), r"d_abort: missing required field"),
    ("missing prim field", lambda d: d["primitive"][1].pop("to"), r"primitive\[1\]\.to"),
    (
        "unknown key",
        lambda d: d.update(goal_radus=3.0),
        r"goal_radus: unknown key \(did you mean 'goal_radius'\?\)",
    ),
    (
        "unknown prim key",
        lambda d: d["primitive"][4].update(depht=5.0),
        r"primitive\[4\]\.depht: unknown key \(did you mean 'depth'",
    ),
    ("unknown kind", lambda d: d["primitive"][0].update(kind="openin"), r"did you mean 'opening'"),
    ("wrong type", lambda d: d.update(ee_speed="fast"), r"ee_speed: expected a number"),
    ("bool number", lambda d: d.update(max_steps=True), r"max_steps: expected an integer"),
    ("point type", lambda d: d["primitive"][4].update(at=[1.0]), r"primitive\[4\]\.at"),
    ("nan", lambda d: d.update(d_abort=math.nan), r"d_abort: must be finite"),
    ("inf length", lambda d: d["initial_design"].__setitem__(1, math.inf), r"initial_design\[1\]"),
    ("neg length", lambda d: d["initial_design"].__setitem__(0, -5.0), r"initial_design\[0\]"),
    ("negative", lambda d: d["fields"].update(thickness=-1.0), r"fields\.thickness: must be >"),
    ("angles count", lambda d: d["initial_angles_deg"].pop(), r"initial_angles_deg: need one"),
    ("no links", lambda d: d.update(initial_design=[], initial_angles_deg=[]), r"1\.\.10"),
    (
        "11 links",
        lambda d: d.update(initial_design=[40.0] * 11, initial_angles_deg=[0.0] * 11),
        r"1\.\.10",
    ),
    ("bad angle", lambda d: d["primitive"][1].update(angle_deg=30), r"primitive\[1\]\.angle_deg"),
    ("pole nan", lambda d: d["primitive"][1].update(pole=[math.nan, 0.0]), r"pole\[0\]"),
    (
        "overlapping walls",
        lambda d: d["primitive"].append(
            {"kind": "wall", "from": [100.0, -10.0], "to": [100.0, 10.0]}
        ),
        r"primitive\[5\]: wall 0 crosses or overlaps wall 0 of primitive\[1\]",
    ),
    (
        "collinear overlap",
        lambda d: d["primitive"].append(
            {"kind": "wall", "from": [0.0, 200.0], "to": [100.0, 200.0]}
        ),
        r"primitive\[5\]: wall 0 crosses or overlaps",
    ),
    ("base inside", lambda d: d.update(base=[100.0, 100.0]), r"base: .* outside the enclosure"),
    (
        "unreachable",
        lambda d: d.update(initial_design=[50.0] * 5),
        r"(target\.path\[\d+\]|primitive\[\d\]\.pole): .*unreachable",
    ),
    (
        "two openings",
        lambda d: d["primitive"].append(dict(d["primitive"][0])),
        r"primitive\[5\]: a scene has at most one opening",
    ),
    (
        "holds_target angle",
        lambda d: d["primitive"][3].update(angle_deg=0),
        r"primitive\[3\]\.angle_deg: holds_target",
    ),
    (
        "attractor no pole",
        lambda d: d["primitive"].append({"kind": "attractor"}),
        r"primitive\[5\]\.pole",
    ),
]


@pytest.mark.parametrize(("label", "mutate", "pattern"), CASES, ids=[c[0] for c in CASES])
def test_malformed_file(tmp_path: Path, label: str, mutate: Any, pattern: str) -> None:
    path = _mutated(tmp_path, mutate)
    with pytest.raises(SceneError, match=pattern) as info:
        read_scene(path)
    assert str(path) in str(info.value)


def test_unmodified_dump_loads(tmp_path: Path) -> None:
    assert read_scene(write(tmp_path, dump(base_dict()))) == load_scene("example1")


@pytest.mark.parametrize(
    ("raw", "pattern"),
    [
        (b"", "empty file"),
        (b"  \n\n", "empty file"),
        (b"# only a comment\n", "empty file"),
        (b"\xff\xfe\x00garbage\x80", "not UTF-8"),
        (b"name = [1, 2\nbase = ", "invalid TOML"),
        (b"name = 'x'\nname = 'y'\n", "invalid TOML"),
    ],
)
def test_empty_and_garbage(tmp_path: Path, raw: bytes, pattern: str) -> None:
    path = write(tmp_path, raw)
    with pytest.raises(SceneError, match=pattern) as info:
        read_scene(path)
    assert str(path) in str(info.value)


# ------------------------------------------------------------------ fuzzing


def _only_scene_error(load: Any) -> None:
    """Run a loader: it returns a Scene or raises SceneError from a real check, nothing else."""
    message = ""
    try:
        result = load()
    except SceneError as exc:
        message = str(exc)
    else:
        assert isinstance(result, Scene)
    assert "unexpected invalid content" not in message, message


_junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.lists(st.integers(-500, 500), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


def _paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


BASE = base_dict()
PATHS = _paths(BASE)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    edits=st.lists(
        st.tuples(st.sampled_from(PATHS), st.sampled_from(["delete", "replace"]), _junk),
        min_size=1,
        max_size=3,
    )
)
def test_fuzz_dict_only_scene_error(edits: list[tuple[tuple[Any, ...], str, Any]]) -> None:
    d = copy.deepcopy(BASE)
    for path, action, value in edits:
        parent = d
        try:
            for key in path[:-1]:
                parent = parent[key]
            if action == "delete":
                del parent[path[-1]]
            else:
                parent[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # the path no longer exists after an earlier edit
    _only_scene_error(lambda: parse_scene(d, source="fuzz"))


@settings(max_examples=200, deadline=None)
@given(raw=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_fuzz_bytes_only_scene_error(raw: bytes) -> None:
    _only_scene_error(lambda: load_scene_bytes(raw, source="fuzz"))


@settings(max_examples=100, deadline=None)
@given(cut=st.integers(min_value=0, max_value=3000))
def test_fuzz_truncated_file_only_scene_error(cut: int) -> None:
    raw = (SCENE_DIR / "example1.toml").read_bytes()[:cut]
    _only_scene_error(lambda: load_scene_bytes(raw, source="fuzz"))
