"""Fuzz: the shipped scene files, mutated, give a SceneError naming the key or a working scene.

Hypothesis picks a shipped scene file, a key anywhere in it (a top-level key, a ``[fields]``
entry, a primitive's key, a coordinate inside a point, a target point) and a mutation: the key
dropped, its value replaced by an extreme (0, -1, 1e300, NaN, inf, a huge integer, an empty
list, a table, a boolean) or by hostile text (``../../x``, ``/abs``, a NUL, a newline,
``$\\frac{1}{$``, an emoji, ``''``). The outcome must be one of:

- a :class:`SceneError` naming the mutated key (or a key containing it, or one inside it:
  ``base`` for a mutated ``base[0]``, ``target.path[0]`` for a mutated ``target.path``);
- when the mutation is itself valid (a finite number for a number, an optional key dropped),
  a SceneError of a check that reads that value with others, naming its own key (the base
  moved into the enclosure, a target point out of reach);
- a scene that loads and whose initial design evaluates (:func:`evaluate_design`) without
  any exception.

The loader's safety net (``unexpected invalid content``, any exception from deep inside turned
into a SceneError) counts as a failure here: every case must be a check's own message.

CI runs 60 examples; ``ARMBOX_FUZZ_EXAMPLES=2000`` runs more, ``ARMBOX_FUZZ_EXHAUSTIVE=1``
runs every mutation of every file (about 15,000; marked slow), and
``ARMBOX_FUZZ_REPORT=FILE`` writes the counts of each outcome there (JSON).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import sys
from collections import Counter
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armbox_gym.scene.library import SCENE_DIR, list_scenes
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import parse_scene
from armbox_gym.sim.evaluation import evaluate_design

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

EXAMPLES = int(os.environ.get("ARMBOX_FUZZ_EXAMPLES", "60"))
DOCS = {name: tomllib.loads((SCENE_DIR / f"{name}.toml").read_text()) for name in list_scenes()}

EXTREMES: list[Any] = [0, -1, 1e300, -1e300, math.nan, math.inf, -math.inf, 10**30, 2**63, []]
EXTREMES += [{}, True, 0.0, 1e-300, [[]], [math.nan, 0.0]]
HOSTILE = ["../../x", "/abs", "a\x00b", "line\nbreak", "$\\frac{1}{$", "\U0001f916", ""]

OPTIONAL = {"description", "name", "pole", "stub", "pole_depth", "holds_target"}
OPTIONAL |= {"max_joint_speed", "region", "spacing", "link_crossing"}
OPTIONAL |= {"thickness", "strength", "angle_deg", "exponent"}  # a primitive's field keys

COUNTS: Counter[str] = Counter()


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path in a parsed TOML document (tables and arrays, to the numbers)."""
    out: list[tuple[Any, ...]] = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        out.append((*prefix, k))
        if isinstance(v, dict | list):
            out.extend(_paths(v, (*prefix, k)))
    return out


ALL_PATHS = {name: _paths(doc) for name, doc in DOCS.items()}


def _key(path: tuple[Any, ...]) -> str:
    """How the loader names a key path: ``primitive[2].from[0]``."""
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out


def _related(named: str, mutated: str) -> bool:
    """Whether an error naming ``named`` names the key ``mutated``, its container or a part."""
    if named == mutated:
        return True
    inner, outer = (named, mutated) if len(named) > len(mutated) else (mutated, named)
    return inner.startswith(outer) and inner[len(outer)] in "[."


def _named_key(message: str) -> str:
    """The key an error names: ``fuzz: primitive[2].from: ...`` -> ``primitive[2].from``."""
    assert message.startswith("fuzz: "), message
    return message.removeprefix("fuzz: ").split(": ", 1)[0]


def _valid_kind(old: Any, new: Any) -> bool:
    """A mutation that is itself a valid value: a finite number for a number."""
    num = (int, float)
    return (
        isinstance(old, num)
        and not isinstance(old, bool)
        and isinstance(new, num)
        and not isinstance(new, bool)
        and math.isfinite(new)
        and abs(new) <= 1e6
    )


def _outcome(name: str, doc: dict[str, Any], key: str, what: str) -> str:
    """Load a mutated document and classify the outcome; assert it is an allowed one."""
    try:
        scene = parse_scene(doc, source="fuzz")
    except SceneError as exc:
        message = str(exc)
        assert "unexpected invalid content" not in message, (name, key, message)
        named = _named_key(message)
        if _related(named, key) or re.search(rf"\b{re.escape(key)}\b", message):
            return "scene_error_naming_the_key"
        assert what == "valid", (name, key, what, message)
        return "scene_error_of_a_dependent_check"
    ev = evaluate_design(scene, scene.initial_design)
    assert ev.outcome is not None
    return "loaded_and_evaluated"


def _mutate(name: str, path: tuple[Any, ...], how: str, new: Any) -> tuple[dict[str, Any], str]:
    """The document with ``path`` dropped (``how == "drop"``) or set to ``new``; its kind."""
    doc = copy.deepcopy(DOCS[name])
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    last = path[-1]
    old = parent[last]
    if how == "drop":
        del parent[last]
        # an optional key or one entry of an array left out: a valid file
        return doc, "valid" if isinstance(last, int) or last in OPTIONAL else "drop"
    parent[last] = new
    return doc, "valid" if _valid_kind(old, new) else how


@st.composite
def mutations(draw: st.DrawFn) -> tuple[str, dict[str, Any], str, str]:
    """(scene, mutated document, mutated key, what was done)."""
    name = draw(st.sampled_from(sorted(DOCS)))
    path = draw(st.sampled_from(ALL_PATHS[name]))
    how = draw(st.sampled_from(["drop", "extreme", "hostile"]))
    new = (
        None if how == "drop" else draw(st.sampled_from(EXTREMES if how == "extreme" else HOSTILE))
    )
    doc, what = _mutate(name, path, how, new)
    return name, doc, _key(path), what


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(mutations())
def test_a_mutated_scene_names_the_key_or_loads_and_evaluates(case):
    COUNTS[_outcome(*case)] += 1


@pytest.mark.slow
@pytest.mark.skipif(
    not os.environ.get("ARMBOX_FUZZ_EXHAUSTIVE"), reason="set ARMBOX_FUZZ_EXHAUSTIVE=1 (~40 s)"
)
def test_every_mutation_of_every_shipped_scene():
    """All of them: every key path of every shipped file times every mutation (~15,000)."""
    cases = (
        [("drop", None)] + [("extreme", v) for v in EXTREMES] + [("hostile", v) for v in HOSTILE]
    )
    for name in sorted(DOCS):
        for path in ALL_PATHS[name]:
            for how, new in cases:
                doc, what = _mutate(name, path, how, new)
                COUNTS["exhaustive_" + _outcome(name, doc, _key(path), what)] += 1


def test_found_by_the_fuzz_a_link_of_1e_300_cm_is_a_point_not_a_division_by_zero():
    # example1_fitted with initial_design[3] = 1e-300: the link's two ends are equal floats,
    # and the pose check's crossing test divided by its zero length (ZeroDivisionError
    # behind the loader's safety net)
    doc = copy.deepcopy(DOCS["example1_fitted"])
    doc["initial_design"][3] = 1e-300
    scene = parse_scene(doc, source="fuzz")
    assert evaluate_design(scene, scene.initial_design).outcome is not None


@pytest.fixture(scope="module", autouse=True)
def _report_counts():
    yield
    out = os.environ.get("ARMBOX_FUZZ_REPORT")
    if out:
        with open(out, "w") as f:
            json.dump({"examples": EXAMPLES, **COUNTS}, f, indent=1)
