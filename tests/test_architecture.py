"""The house's shape (docs/development.md, "Architecture"): imports point down the list of rooms,
and the env's front ends stand side by side on the one core."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Each package and the packages of the project it may import.
MAY_IMPORT = {"backlash_envs": {"backlash_envs"}, "baselines": {"backlash_envs", "baselines"}, "agents": {"backlash_envs", "baselines", "agents"}}


def imported(path: Path) -> set[str]:
    """The modules ``path`` imports (absolute names), at any depth of its code."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names |= {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
    return names


@pytest.mark.parametrize("package", MAY_IMPORT)
def test_imports_point_down_the_list_of_rooms(package):
    for path in (ROOT / package).rglob("*.py"):
        foreign = {name for name in imported(path) if name.split(".")[0] in MAY_IMPORT and name.split(".")[0] not in MAY_IMPORT[package]}
        assert not foreign, f"{path.relative_to(ROOT)} imports {sorted(foreign)}"


def test_the_front_ends_stand_on_the_core_and_never_on_each_other():
    front_ends = {"tracking_env", "vector_env", "gymnax"}
    for name in front_ends:
        modules = imported(ROOT / "backlash_envs" / f"{name}.py")
        assert "backlash_envs.core" in modules or "backlash_envs.core.EnvState" in modules or any(m.startswith("backlash_envs.core") for m in modules)
        others = {f"backlash_envs.{other}" for other in front_ends - {name}}
        assert not {m for m in modules if any(m == o or m.startswith(o + ".") for o in others)}, name
    core = imported(ROOT / "backlash_envs" / "core.py")
    assert not {m for m in core if any(m.startswith(f"backlash_envs.{front}") for front in front_ends)}


def test_no_module_reaches_into_a_batched_envs_single_env():
    # The batched env once kept a single env as its ``template``, read through by three modules.
    for package in MAY_IMPORT:
        for path in (ROOT / package).rglob("*.py"):
            assert ".template" not in path.read_text(), path.relative_to(ROOT)
