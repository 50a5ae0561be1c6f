"""Every number bounded where it must be: scene keys, designs, search settings, CLI flags.

Each bound is checked at its one source of truth (``armbox_gym.scene.validation``,
``armbox_gym.core.kinematics.validate_lengths``, ``agents.search.settings``), with a message
naming the key and the bound; the CLI turns them into one ``armbox: error:`` line.
"""

from __future__ import annotations

import copy
import math
import sys

import pytest

from agents.cli import main
from agents.cli.args import cap_workers
from agents.search.settings import SearchSettings, check_for_design
from agents.setup.calibrate import calibrate
from armbox_gym.envs import ArmBoxEnv
from armbox_gym.scene.library import SCENE_DIR
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import parse_scene
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

EXAMPLE1 = tomllib.loads((SCENE_DIR / "example1.toml").read_text())


def _with(**changes):
    data = copy.deepcopy(EXAMPLE1)
    data.update(changes)
    return data


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("max_steps", 2_000_000_000, "max_steps: must be <= 100,000"),
        ("max_steps", 123456789012345678901234567890, "max_steps: must be <= 100,000"),
        ("max_steps", 0, "max_steps: must be >= 1"),
        ("link_radius", 1e5, "link_radius: must be <= 100 cm"),
        ("goal_radius", 5000.0, "goal_radius: must be <= 1000 cm"),
        ("d_abort", 1e4, "d_abort: must be <= 1000 cm"),
        ("goal_radius", math.inf, "goal_radius: must be finite"),
    ],
)
def test_scalar_settings_out_of_bounds_name_the_key_and_bound(key, value, needle):
    with pytest.raises(SceneError, match="example1") as info:
        parse_scene(_with(**{key: value}), source="example1")
    assert needle in str(info.value)


def test_the_largest_allowed_values_load():
    scene = parse_scene(_with(max_steps=100_000, link_radius=2.0), source="example1")
    assert scene.max_steps == 100_000


def test_an_infinite_field_strength_is_called_not_finite():
    data = _with()
    data["fields"] = {**data["fields"], "strength": math.inf}
    with pytest.raises(SceneError, match=r"fields\.strength: must be finite"):
        parse_scene(data, source="example1")
    with pytest.raises(ValueError, match="strengths: inf must be finite"):
        calibrate("example1", strengths=[math.inf])


def test_too_many_target_points_primitives_and_walls():
    data = _with()
    data["target"] = {"path": [[60.0, 188.0]] * 10_001}
    with pytest.raises(SceneError, match=r"target\.path: at most 10,000 points, got 10,001"):
        parse_scene(data, source="example1")
    data = _with()
    data["primitive"] = data["primitive"] + [data["primitive"][1]] * 5_000
    with pytest.raises(SceneError, match="primitive: at most 5,000 primitives"):
        parse_scene(data, source="example1")
    # 1,700 ledges are 5,100 wall segments: refused on the count, before any pair is tested
    ledge = dict(EXAMPLE1["primitive"][4])
    data = _with(primitive=[EXAMPLE1["primitive"][0]] + [ledge] * 1_700)
    with pytest.raises(SceneError, match="primitive: at most 5,000 wall segments, got 5,10"):
        parse_scene(data, source="example1")


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        (2e6, r"\[1\] is 2000000.0: link lengths must be <= 1,000,000 cm"),
        (-1.0, "must not be negative"),
        (math.nan, "must be finite"),
        (math.inf, "must be finite"),
        (10**400, "must be a sequence of numbers"),
    ],
)
def test_api_designs_meet_the_scene_files_bounds(bad, needle):
    design = [100.0, bad, 75.0, 60.0, 50.0]
    for call in (
        lambda: evaluate_design("example1", design),
        lambda: evaluate_designs("example1", [design]),
        lambda: ArmBoxEnv("example1", lengths=design),
    ):
        with pytest.raises(ValueError, match=needle):
            call()


def test_a_scene_files_design_beyond_1e6_cm_is_refused_naming_the_link():
    with pytest.raises(SceneError, match=r"initial_design\[1\]"):
        parse_scene(_with(initial_design=[100.0, 2e6, 75.0, 60.0, 50.0]), source="x")


@pytest.mark.parametrize("threads", [0, 2.5, True, "2"])
def test_numba_threads_must_be_a_positive_int(threads):
    with pytest.raises(ValueError, match="threads must be an int >= 1"):
        evaluate_designs("figure7", [(40.0,) * 5], threads=threads)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"step": math.inf}, "step must be finite and >= 0.1 cm"),
        ({"step": math.nan}, "step must be finite"),
        ({"step": 1e-9}, "step must be finite and >= 0.1 cm"),
        ({"min_length": math.inf}, "min_length must be finite"),
        ({"min_length": -1.0}, "min_length must be finite and >= 0 cm"),
    ],
)
def test_search_settings_bounds(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        SearchSettings(**kwargs)


def test_search_settings_bounds_relative_to_the_design():
    design = (100.0, 110.0, 75.0, 60.0, 50.0)  # 395 cm
    check_for_design(SearchSettings(step=0.4, min_length=394.0), design)  # the edges pass
    with pytest.raises(ValueError, match=r"step must be >= 0.395 cm .*395 cm"):
        check_for_design(SearchSettings(step=0.3), design)
    with pytest.raises(ValueError, match="min_length must be < the initial design's total"):
        check_for_design(SearchSettings(min_length=395.0), design)


@pytest.mark.parametrize(
    ("flags", "needle"),
    [
        (["--step", "inf"], "--step must be finite and >= 0.1 cm, got inf"),
        (["--step", "1e-9"], "--step must be finite and >= 0.1 cm"),
        (["--step", "0.2"], "--step must be >= 0.395 cm"),
        (["--min-length", "inf"], "--min-length must be finite"),
        (["--min-length", "1000"], "--min-length must be < the initial design's total length"),
    ],
)
def test_cli_search_flags_out_of_bounds_are_one_line(capsys, tmp_path, flags, needle):
    code = main(["search", "example1", "--db", str(tmp_path / "r.db"), "--quiet", *flags])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert err.startswith("armbox: error:"), err
    assert needle in err, err
    assert not (tmp_path / "r.db").exists()  # refused before anything is written


def test_workers_are_capped_at_the_cpu_count_with_a_message(capsys):
    assert cap_workers(30, cpus=2) == 2
    assert "--workers 30 capped at 2, the number of CPUs" in capsys.readouterr().err
    assert cap_workers(2, cpus=2) == 2
    assert capsys.readouterr().err == ""
