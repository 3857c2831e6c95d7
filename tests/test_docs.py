"""The documentation site's sources: generated env pages, a complete API reference, the changelog in step."""

import pkgutil
import re
from pathlib import Path

import pytest

import backlash_envs
from backlash_envs.registration import ALL_ENV_IDS, PAPER_ENV_IDS, VERSION, versioned

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def test_the_api_reference_documents_every_module():
    listed = set(re.findall(r"automodule:: ([\w.]+)", (DOCS / "api.md").read_text()))
    for package in ("backlash_envs", "baselines", "agents"):
        modules = {package} | {info.name for info in pkgutil.walk_packages([str(ROOT / package)], prefix=f"{package}.")}
        assert modules <= listed, f"docs/api.md misses {sorted(modules - listed)}"


def test_every_env_page_has_gymnasiums_sections_and_its_figures(tmp_path, load_repo_module):
    env_pages = load_repo_module("docs/_ext/env_pages.py")
    pages = env_pages.write_env_pages(tmp_path)
    assert sorted(page.stem for page in pages) == sorted(env_id.split("/")[1] for env_id in ALL_ENV_IDS)
    for page in pages:
        text = page.read_text()
        headings = re.findall(r"^## (.+)$", text, re.M)
        assert headings == list(env_pages.SECTIONS)
        for figure in re.findall(r"\]\((figures/[^)]+)\)", text):
            assert (tmp_path / figure).stat().st_size > 5_000
        assert ":class:`" not in text  # reST roles are turned into MyST's
    randomized = (tmp_path / "Example1Randomized-v1.md").read_text()
    assert "'randomize': True" in randomized and "(Example1-v1.md)" in randomized


def test_an_env_docstring_without_a_section_is_refused(load_repo_module):
    env_pages = load_repo_module("docs/_ext/env_pages.py")

    class Partial:
        """
        ## Description

        Only this.
        """

    with pytest.raises(ValueError, match="Action Space"):
        env_pages.docstring_sections(Partial)


def test_the_changelog_names_every_env_with_its_current_version(load_repo_module):
    changelog = (ROOT / "CHANGELOG.md").read_text()
    history = load_repo_module("docs/_ext/env_pages.py").docstring_sections(backlash_envs.BacklashTrackingEnv)["Version History"]
    versions = re.findall(r"^\* (v\d+):", history, re.M)
    # Newest first, as Gymnasium's envs list them; every registered id is of one of them.
    assert versions and versions[0] == ALL_ENV_IDS[0].rsplit("-", 1)[1] == VERSION and sorted(versions, reverse=True) == versions
    for env_id in ALL_ENV_IDS:
        version = env_id.rsplit("-", 1)[1]
        assert version in versions
        assert re.search(rf"`{re.escape(env_id)}`\s+\({version}\)", changelog), f"CHANGELOG.md lacks `{env_id}` ({version})"
    released = changelog[changelog.index("## [0.1.0]") :]
    for env_id in PAPER_ENV_IDS:
        assert f"`{versioned(env_id, 'v0')}` (v0)" in released  # the paper's envs shipped in 0.1.0
