"""Model folders are data: nothing in one is unpickled, and every file is checked by its SHA-256."""

import base64
import json
import pickle
import shutil
import zipfile

import pytest

from agents.common.agent_policy import AgentPolicy
from agents.common.model_files import file_digests, load_model, read_normalization, safe_custom_objects
from agents.common.pretrained import pretrained_folder, shipped_seeds

ARM = "backlash_envs/RobotArm-v1"


class WritesAFile:
    """Unpickling this writes ``path``: the proof that a loader ran a file's code."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def planted_pickle(path):
    # pickle of io.open(path, "w"): creating the object creates the file.
    return pickle.dumps(WritesAFile(path))


@pytest.fixture
def folder(tmp_path):
    if not shipped_seeds("sac", ARM):
        pytest.skip("no shipped sac")
    copy = tmp_path / "sac"
    shutil.copytree(pretrained_folder("sac", ARM, 0), copy)
    return copy


def rewrite_digests(folder):
    metadata = json.loads((folder / "metadata.json").read_text())
    metadata["files"] = file_digests(folder)
    (folder / "metadata.json").write_text(json.dumps(metadata))


def test_the_planted_pickle_really_writes_its_file(tmp_path):
    pickle.loads(planted_pickle(tmp_path / "ran"))  # the test's own pickle, to show what the loader must never do
    assert (tmp_path / "ran").exists()


def test_a_folder_with_only_a_pickled_normaliser_is_refused_and_runs_nothing(folder, tmp_path):
    (folder / "normalization.json").unlink()
    (folder / "vecnormalize.pkl").write_bytes(planted_pickle(tmp_path / "ran"))
    with pytest.raises(ValueError, match="vecnormalize.pkl is a pickle, which this version never loads"):
        AgentPolicy.load(folder)
    assert not (tmp_path / "ran").exists()


def test_a_pickle_inside_model_zip_is_never_unpickled_even_with_matching_digests(folder, tmp_path):
    # The attacker rewrites model.zip's data with a planted pickle for the policy class and for an
    # extra key, and recomputes every digest: the loader still unpickles nothing.
    archive = folder / "model.zip"
    with zipfile.ZipFile(archive) as source:
        entries = {name: source.read(name) for name in source.namelist()}
    data = json.loads(entries["data"])
    planted = base64.b64encode(planted_pickle(tmp_path / "ran")).decode()
    data["policy_class"][":serialized:"] = planted
    with zipfile.ZipFile(archive, "w") as target:
        for name, content in entries.items():
            target.writestr(name, json.dumps(data) if name == "data" else content)
    rewrite_digests(folder)
    agent = AgentPolicy.load(folder)  # the policy class comes from the algorithm, not the file
    assert agent.model.policy.__class__.__name__ == "SACPolicy" and not (tmp_path / "ran").exists()
    data["smuggled"] = {":type:": "<class 'object'>", ":serialized:": planted}
    with zipfile.ZipFile(archive, "w") as target:
        for name, content in entries.items():
            target.writestr(name, json.dumps(data) if name == "data" else content)
    rewrite_digests(folder)
    with pytest.raises(ValueError, match="pickled 'smuggled', which this loader does not replace"):
        AgentPolicy.load(folder)
    assert not (tmp_path / "ran").exists()


@pytest.mark.parametrize("name", ["model.zip", "normalization.json", "probe.json", "learning_curve.csv"])
def test_a_tampered_or_truncated_file_is_named(folder, name):
    path = folder / name
    path.write_bytes(path.read_bytes()[:-7])
    with pytest.raises(ValueError, match=rf"{name} does not match the SHA-256 in metadata.json"):
        AgentPolicy.load(folder)


def test_a_folder_without_digests_or_with_a_file_gone_is_refused(folder):
    (folder / "probe.json").unlink()
    with pytest.raises(ValueError, match="probe.json is missing"):
        AgentPolicy.load(folder)
    metadata = json.loads((folder / "metadata.json").read_text())
    del metadata["files"]
    (folder / "metadata.json").write_text(json.dumps(metadata))
    with pytest.raises(ValueError, match="lists no SHA-256"):
        AgentPolicy.load(folder)


def test_every_pickled_entry_of_the_shipped_models_has_a_safe_replacement():
    from agents.common.agent_policy import algorithm_class
    from agents.common.pretrained import PRETRAINED_DIR

    for archive in sorted(PRETRAINED_DIR.rglob("model.zip")):
        metadata = json.loads((archive.parent / "metadata.json").read_text())
        custom = safe_custom_objects(archive, algorithm_class(metadata["algo"]), metadata["policy"])
        with zipfile.ZipFile(archive) as source:
            pickled = {key for key, value in json.loads(source.read("data")).items() if isinstance(value, dict) and ":serialized:" in value}
        assert pickled == set(custom), archive
    model = load_model(algorithm_class("sac"), archive if metadata["algo"] == "sac" else pretrained_folder("sac", ARM) / "model.zip", "MlpPolicy")
    assert model.action_space.low.tolist() == [-1.0] and model.action_space.high.tolist() == [1.0]


def test_normalisation_statistics_are_checked(tmp_path):
    path = tmp_path / "normalization.json"
    path.write_text(json.dumps({"norm_obs": True, "mean": [0.0, 1.0], "var": [1.0, -1.0], "clip_obs": 10.0, "epsilon": 1e-8}))
    with pytest.raises(ValueError, match="expected 2 finite means and variances >= 0"):
        read_normalization(path, 2)
    path.write_text("not json")
    with pytest.raises(ValueError, match="cannot read normalisation statistics"):
        read_normalization(path, 2)
