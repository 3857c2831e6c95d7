"""A published package's files: the licence pyproject names, a citation entry with the paper, one version."""

from pathlib import Path

import tomllib
import yaml

import backlash_envs

ROOT = Path(__file__).resolve().parent.parent


def test_the_licence_file_is_the_text_of_the_licence_pyproject_names():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "MIT"}
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n") and "Permission is hereby granted, free of charge" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND' in text


def test_the_citation_file_is_valid_cff_and_cites_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    # The keys CFF 1.2.0 requires, and the types it gives them.
    assert cff["cff-version"] == "1.2.0" and isinstance(cff["message"], str) and isinstance(cff["title"], str)
    assert cff["authors"] and all("name" in author or "family-names" in author for author in cff["authors"])
    assert cff["type"] == "software" and cff["license"] == "MIT"
    (paper,) = cff["references"]
    assert paper["type"] == "article" and paper["journal"] == "IEEE Transactions on Cybernetics"
    assert (paper["year"], paper["volume"], paper["issue"]) == (2016, 46, 6)
    assert [author["family-names"] for author in paper["authors"]] == ["Lai", "Liu", "Zhang", "Chen"]
    assert "Asymmetric Actuator Backlash" in paper["title"]


def test_the_version_lives_in_one_place():
    from importlib.metadata import version

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "backlash_envs.__version__"}
    assert version("backlash-envs") == backlash_envs.__version__
    assert yaml.safe_load((ROOT / "CITATION.cff").read_text())["version"] == backlash_envs.__version__
