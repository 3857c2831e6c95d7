"""One writer per model folder: two grids on one folder share its seeds; a dead holder's lock is free."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from agents.common.locks import FolderBusy, folder_lock

ENV = "backlash_envs/RobotArmRandomized-v1"
BACKLASH = Path(sys.executable).parent / "backlash"
HOLD = "import sys, time\nfrom agents.common.locks import folder_lock\nwith folder_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n"


def test_a_live_holder_is_named_and_a_dead_ones_lock_is_free(tmp_path):
    folder = tmp_path / "seed0"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(FolderBusy, match=rf"being written by another process \(pid {holder.pid}\)"):
        with folder_lock(folder):
            pass
    holder.kill()  # SIGKILL: no cleanup runs, the kernel releases the lock
    holder.wait()
    with folder_lock(folder):
        assert (tmp_path / ".seed0.lock").read_text() == str(os.getpid())


WAIT_THEN_HOLD = (
    "import sys, time\nfrom agents.common.locks import folder_lock\nprint('waiting', flush=True)\n"
    "with folder_lock(sys.argv[1], wait=True):\n    start = time.monotonic()\n    time.sleep(0.5)\n"
    "    print(start, time.monotonic(), flush=True)\n"
)


def test_a_finished_holder_removes_its_lock_and_every_waiter_holds_it_alone(tmp_path):
    folder, lock = tmp_path / "seed0", tmp_path / ".seed0.lock"

    def waiter():
        process = subprocess.Popen([sys.executable, "-c", WAIT_THEN_HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
        assert process.stdout.readline().strip() == "waiting"
        return process

    with folder_lock(folder):
        assert lock.read_text() == str(os.getpid())
        waiters = [waiter(), waiter()]  # they wait on the file this holder removes
        time.sleep(0.5)
    waiters.append(waiter())  # this one opens the path after the removal
    spans = sorted(tuple(map(float, process.stdout.readline().split())) for process in waiters)
    assert [process.wait(timeout=60) for process in waiters] == [0, 0, 0]
    assert all(earlier[1] <= later[0] for earlier, later in zip(spans, spans[1:])), spans  # never two holders at once
    assert not lock.exists()  # the last one out removed it


@pytest.mark.slow
def test_two_grids_on_one_folder_train_each_seed_once(tmp_path):
    hyperparams = tmp_path / "sac.yml"
    # SB3's backend, which starts faster than SBX's: the locks do not depend on it.
    tiny = {"policy": "MlpPolicy", "n_timesteps": 300, "learning_starts": 50, "buffer_size": 1000, "batch_size": 32, "validation_scenarios": 2}
    tiny["backend"] = "sb3"
    hyperparams.write_text(yaml.safe_dump({ENV: tiny}))
    command = [str(BACKLASH), "train", "--algo", "sac", "--env", ENV, "--seeds", "0", "1", "2", "--out", str(tmp_path / "grid")]
    command += ["--hyperparams", str(hyperparams), "--no-progress"]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    second = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    outputs = [process.communicate(timeout=600) for process in (first, second)]
    assert first.returncode == second.returncode == 0, [err[-1500:] for _, err in outputs]
    lines = [line for out, _ in outputs for line in out.splitlines() if line.startswith("seed ")]
    trained = sorted(line.split(":")[0] for line in lines if "trained in" in line)
    skipped = sorted(line.split(":")[0] for line in lines if "already there, skipped" in line)
    assert trained == ["seed 0", "seed 1", "seed 2"] and skipped == ["seed 0", "seed 1", "seed 2"]  # each once, each reported twice
    for seed in range(3):
        assert (tmp_path / "grid" / f"seed{seed}" / "model.zip").is_file()
    assert not list((tmp_path / "grid").glob(".*.lock"))  # finished runs leave no lock files
