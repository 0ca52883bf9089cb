"""The shape the code keeps: the import-linter contracts, and no module using another module's
private (``_name``) names — in the package, its tests and its benchmarks."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TREES = ("delaycomp", "tests", "bench")


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(importer: str, is_package: bool, module: str | None, level: int) -> str:
    if not level:
        return module or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def private_uses(path: Path) -> list[str]:
    """``"file:line: name"`` for every private name of another delaycomp module this file
    imports or reads as an attribute of an imported delaycomp module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = _module_name(path)
    is_package = path.name == "__init__.py"
    found, modules = [], {}  # local name → imported delaycomp module
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            src = _resolve(me, is_package, node.module, node.level)
            if not src.startswith("delaycomp") or src == me:
                continue
            for alias in node.names:
                full = f"{src}.{alias.name}"
                if _private(alias.name) and not _is_module(full):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {full}")
                elif _is_module(full):
                    modules[alias.asname or alias.name] = full
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("delaycomp") and alias.asname:
                    modules[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and _private(node.attr)
                and modules[node.value.id] != me):
            found.append(f"{path.relative_to(ROOT)}:{node.lineno}: "
                         f"{modules[node.value.id]}.{node.attr}")
    return found


def test_no_module_uses_another_modules_private_names():
    found = [u for tree in TREES for p in sorted((ROOT / tree).rglob("*.py"))
             for u in private_uses(p)]
    assert not found, "private names used across modules:\n" + "\n".join(found)


def test_the_private_name_check_finds_a_private_import(tmp_path, monkeypatch):
    # the check itself must be able to fail
    probe = ROOT / "tests" / "_probe_private_import.py"
    probe.write_text("from delaycomp.scenario.strict_yaml import _scalar\n"
                     "from delaycomp.traces import trace_file\n"
                     "trace_file._write_case\n", encoding="utf-8")
    try:
        found = private_uses(probe)
    finally:
        probe.unlink()
    assert [f.split(": ")[1] for f in found] == ["delaycomp.scenario.strict_yaml._scalar",
                                                "delaycomp.traces.trace_file._write_case"]


def test_import_contracts_hold():
    lint = pytest.importorskip("importlinter.cli")
    assert lint.lint_imports(config_filename=str(ROOT / "pyproject.toml")) == 0
