"""The tests' own house: folders that mirror the packages, helpers in one package, no test file
importing another (issue 22).

Every test module lives in a folder of ``tests/`` named after the package it tests
(``tests/core`` for ``armbox_gym/core``, ``tests/agents/setup`` for ``agents/setup``,
``tests/experiments`` for ``experiments``), or in ``tests/house`` (the repository's rules) or
``tests/support`` (the helpers, imported as ``tests.support.<name>``). Imports are read with
:mod:`ast`, so a test module importing another is caught whatever the spelling (``tests.x.test_y``,
``test_y`` off ``sys.path``, or relative). Every ``tests/...py`` path the code, the docs and
the CI script mention exists.
"""

from __future__ import annotations

import ast
import re
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "tests"
OWN = {"house", "support"}
"""The folders of ``tests/`` that mirror no package: the repository's rules, the helpers."""
PACKAGE_ROOTS = ("armbox_gym", "")
"""Where a tests folder's package is looked for: ``tests/<a>/<b>`` mirrors ``armbox_gym/<a>/<b>``
or ``<a>/<b>`` (``agents/...``, ``experiments``)."""


def python_files(tests: Path) -> list[Path]:
    return sorted(p for p in tests.rglob("*.py") if "__pycache__" not in p.parts)


def python_folders(tests: Path) -> list[Path]:
    """``tests/`` and every folder under it holding a Python file at any depth (not data)."""
    folders = {tests}
    for path in python_files(tests):
        folders.update(p for p in path.parents if p.is_relative_to(tests))
    return sorted(folders)


# The checks take the folder as an argument, so that the last test can show each fails on a
# constructed tree with its fault, not only that it passes on this one.


def loose_test_modules(tests: Path) -> list[str]:
    """Test modules directly in ``tests/`` (each belongs in the folder of what it tests)."""
    return [p.name for p in sorted(tests.glob("test_*.py"))]


def folders_without_init(tests: Path) -> list[str]:
    """Folders of Python files without ``__init__.py`` (pytest would import them by basename)."""
    return [
        str(f.relative_to(tests.parent))
        for f in python_folders(tests)
        if not (f / "__init__.py").is_file()
    ]


def folders_mirroring_nothing(tests: Path, root: Path) -> list[str]:
    """Folders of ``tests/`` (but :data:`OWN`) named after no package folder under ``root``."""
    found = []
    for folder in python_folders(tests):
        parts = folder.relative_to(tests).parts
        if not parts or parts[0] in OWN:
            continue
        if not any((root / base / Path(*parts)).is_dir() for base in PACKAGE_ROOTS):
            found.append(str(folder.relative_to(root)))
    return found


def _imported_modules(path: Path, tests: Path) -> list[tuple[int, str]]:
    """(line, dotted module) of every import in ``path``, relative imports made absolute."""
    package = path.parent.relative_to(tests.parent).parts
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package[: len(package) - node.level + 1]
                base = ".".join([*up, *([base] if base else [])])
            out.append((node.lineno, base))
            out += [(node.lineno, f"{base}.{a.name}") for a in node.names]  # from x import test_y
    return out


def imports_of_test_modules(tests: Path) -> list[str]:
    """``file:line module`` of every import of a test module (``test_*``) by any tests file."""
    found = []
    for path in python_files(tests):
        for line, module in _imported_modules(path, tests):
            if module.rpartition(".")[2].startswith("test_"):
                found.append(f"{path.relative_to(tests.parent)}:{line} {module}")
    return found


def duplicate_test_names(tests: Path) -> list[str]:
    """Test module names found more than once under ``tests/`` (each name says one thing)."""
    names = Counter(p.name for p in python_files(tests) if p.name.startswith("test_"))
    return sorted(name for name, count in names.items() if count > 1)


def test_no_test_module_sits_directly_in_tests() -> None:
    assert loose_test_modules(TESTS) == []


def test_every_tests_folder_is_a_package() -> None:
    assert (TESTS / "__init__.py").is_file()
    assert folders_without_init(TESTS) == []


def test_every_tests_folder_mirrors_a_package() -> None:
    assert folders_mirroring_nothing(TESTS, ROOT) == []


def test_no_test_module_imports_another() -> None:
    assert imports_of_test_modules(TESTS) == []


def test_test_module_names_are_unique_across_tests() -> None:
    assert duplicate_test_names(TESTS) == []


TEXT_FOLDERS = ("armbox_gym", "agents", "experiments", "docs", "tests")
TEXT_FILES = ("README.md", "pyproject.toml", ".ci/run")
TESTS_PATH = re.compile(r"\btests/[\w/]+\.py\b")
ELSEWHERE = {
    ("tests/envs/test_envs_registry.py", "tests/envs/test_envs.py"),  # Gymnasium's own file
}
"""(file, mention) of tests files of other repositories."""


def dangling_tests_paths(root: Path) -> list[str]:
    """``file: tests/...py`` for every mention of a tests file that does not exist."""
    texts = [root / name for name in TEXT_FILES]
    for folder in TEXT_FOLDERS:
        texts += [p for p in (root / folder).rglob("*") if p.suffix in (".py", ".md", ".toml")]
    found = []
    for text in sorted(t for t in texts if t.is_file() and "__pycache__" not in t.parts):
        name = str(text.relative_to(root))
        if name == "tests/house/test_tests_layout.py":  # its constructed trees' paths
            continue
        for mention in sorted(set(TESTS_PATH.findall(text.read_text(errors="replace")))):
            if not (root / mention).is_file() and (name, mention) not in ELSEWHERE:
                found.append(f"{name}: {mention}")
    return found


def test_every_tests_path_in_the_code_and_docs_exists() -> None:
    assert dangling_tests_paths(ROOT) == []


def test_the_checks_catch_what_they_claim(tmp_path: Path) -> None:
    """Each check fails on a tree with its fault, and passes on the same tree without it."""
    tests = tmp_path / "tests"
    (tests / "core").mkdir(parents=True)
    (tmp_path / "armbox_gym" / "core").mkdir(parents=True)
    for f in (tests / "__init__.py", tests / "core" / "__init__.py"):
        f.write_text("")
    (tests / "core" / "test_a.py").write_text("import math\n")
    (tests / "data").mkdir()
    (tests / "data" / "scene.toml").write_text("")  # data folders need no __init__.py
    assert loose_test_modules(tests) == []
    assert folders_without_init(tests) == []
    assert folders_mirroring_nothing(tests, tmp_path) == []
    assert imports_of_test_modules(tests) == []
    assert duplicate_test_names(tests) == []

    (tests / "test_loose.py").write_text("")
    assert loose_test_modules(tests) == ["test_loose.py"]

    (tests / "core" / "test_b.py").write_text(
        "from tests.core.test_a import x\nimport test_a\nfrom . import test_a\n"
        "from .test_a import y\nfrom tests.core import test_a as t\nfrom tests.support import z\n"
    )
    assert imports_of_test_modules(tests) == [
        "tests/core/test_b.py:1 tests.core.test_a",
        "tests/core/test_b.py:2 test_a",
        "tests/core/test_b.py:3 tests.core.test_a",
        "tests/core/test_b.py:4 tests.core.test_a",
        "tests/core/test_b.py:5 tests.core.test_a",
    ]

    (tests / "sim").mkdir()
    (tests / "sim" / "test_a.py").write_text("")
    assert folders_without_init(tests) == ["tests/sim"]
    assert folders_mirroring_nothing(tests, tmp_path) == ["tests/sim"]
    assert duplicate_test_names(tests) == ["test_a.py"]

    (tmp_path / "README.md").write_text("see tests/core/test_a.py and tests/test_gone.py\n")
    assert dangling_tests_paths(tmp_path) == ["README.md: tests/test_gone.py"]
