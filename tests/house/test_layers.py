"""The layering as a test: the import-linter contracts in pyproject.toml, and no private name
imported from another folder.

The contracts: experiments -> agents -> armbox_gym; inside armbox_gym
envs -> render -> sim -> scene -> core; core and scene import neither pymunk nor gymnasium;
the world imports no gymnasium; no import cycle between siblings in the three packages; nothing
shipped (nor the experiments) imports ``tests``; each optional extra (ray, optuna, torch/SB3,
the drawing libraries, ompl) imported directly only by its one home; yourdfpy nowhere.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("armbox_gym", "agents", "experiments")


def test_import_contracts_are_kept(capsys: pytest.CaptureFixture[str]) -> None:
    from importlinter import cli as importlinter_cli  # the dev extra: the contract must run

    cwd = os.getcwd()
    os.chdir(ROOT)  # the root packages must be importable from here
    try:
        code = importlinter_cli.lint_imports(
            config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True
        )
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "0 broken" in out


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _private_imports_across_folders() -> list[str]:
    found = []
    for package in (*PACKAGES, "tests"):
        for path in sorted((ROOT / package).rglob("*.py")):
            importer = _module_name(path)
            folder = importer if path.name == "__init__.py" else importer.rpartition(".")[0]
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if not isinstance(node, ast.ImportFrom) or node.level or not node.module:
                    continue
                if node.module.split(".")[0] not in PACKAGES:
                    continue
                source_folder = node.module.rpartition(".")[0]
                private = [a.name for a in node.names if a.name.startswith("_")]
                if private and source_folder != folder and node.module != folder:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.module} {private}")
    return found


def test_no_private_name_is_imported_from_another_folder() -> None:
    assert _private_imports_across_folders() == []
