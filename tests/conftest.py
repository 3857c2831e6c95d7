"""Test-wide settings and fixtures."""

import importlib.util
import json
import os
from pathlib import Path

import pytest

# Ray's single-machine mode is read when Ray is first imported: any local instance a test starts
# listens on 127.0.0.1 only.
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def load_repo_module():
    """Import a module of the repository that is not in a package (``.ci/``, ``docs/_ext/``) by its path."""

    def load(relative_path: str):
        path = ROOT / relative_path
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


def pytest_collection_modifyitems(items):
    """Under mutmut (which sets ``MUTANT_UNDER_TEST`` and runs in its ``mutants/`` folder, beside its
    ``mutmut-stats.json``), run a mutant's tests fastest first: mutmut stops at the first failure, so
    a mutant costs the time of its quickest failing test instead of whichever test came first."""
    stats = Path.cwd() / "mutmut-stats.json"
    if not os.environ.get("MUTANT_UNDER_TEST") or not stats.is_file():
        return
    durations = json.loads(stats.read_text()).get("duration_by_test", {})
    items.sort(key=lambda item: durations.get(item.nodeid, 0.0))
