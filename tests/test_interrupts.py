"""SIGINT and SIGTERM on the long commands: one line, status 130 or 143, no traceback, and nothing
left that looks finished (each writes into a hidden staging folder that the interrupt removes)."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BACKLASH = Path(sys.executable).parent / "backlash"
ARM = "backlash_envs/RobotArm-v1"

COMMANDS = {
    "compare": ["compare", "--envs", ARM, "--policies", "scheme1", "scheme2", "scheme1_aw", "--splits", "all", "--no-progress"],
    "score": ["score", "scheme1", "--envs", ARM, "--splits", "all", "--no-progress"],
    "reproduce": ["reproduce"],
    "train": ["train", "--algo", "sac", "--env", "backlash_envs/RobotArmRandomized-v1", "--timesteps", "100000", "--no-progress"],
}


def interrupt(command, sig, tmp_path):
    out = tmp_path / "out"
    argv = [str(BACKLASH), *COMMANDS[command], "--out", str(out)]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    staging = tmp_path / ".out.partial"
    deadline = time.time() + 120
    while not staging.exists() and process.poll() is None and time.time() < deadline:
        time.sleep(0.05)  # the command has claimed its staging folder: its handlers are in place
    assert process.poll() is None, process.communicate()
    time.sleep(0.5)
    workers = children(process.pid)
    while command == "compare" and not workers and process.poll() is None and time.time() < deadline:
        time.sleep(0.05)  # compare's worker processes have started: the interrupt must end them too
        workers = children(process.pid)
    process.send_signal(sig)
    # compare's running jobs (every split of a task) take minutes: its workers are ended, not waited for.
    _, stderr = process.communicate(timeout=60 if command == "compare" else 120)
    if command == "compare":
        assert workers and not any(alive(pid, within=10.0) for pid in workers), workers
    return process.returncode, stderr, out, staging


def children(pid):
    # The processes whose parent is ``pid`` (Linux's /proc).
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid, within):
    # Whether ``pid`` still runs (not a zombie) after waiting up to ``within`` seconds for it to end.
    deadline = time.time() + within
    while time.time() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            return False
        if state == "Z":
            return False
        time.sleep(0.05)
    return True


@pytest.mark.parametrize("command", ["compare", "score", "reproduce", "train"])
def test_sigint_ends_in_one_line_and_leaves_nothing_finished(command, tmp_path):
    status, stderr, out, staging = interrupt(command, signal.SIGINT, tmp_path)
    assert status == 130, stderr
    # Half a second in, training has written no checkpoint: its partial folder goes too.
    kept = "nothing unfinished was kept" + ("" if command != "train" else " (no checkpoint had been written yet)")
    assert "Traceback" not in stderr and stderr.strip().splitlines()[-1] == f"backlash {command}: interrupted (SIGINT); {kept}"
    assert not out.exists() and not staging.exists()


@pytest.mark.parametrize("command", ["compare", "train"])
def test_sigterm_ends_in_one_line_with_status_143(command, tmp_path):
    status, stderr, out, _ = interrupt(command, signal.SIGTERM, tmp_path)
    assert status == 143 and "Traceback" not in stderr
    kept = "nothing unfinished was kept" + ("" if command != "train" else " (no checkpoint had been written yet)")
    assert stderr.strip().splitlines()[-1] == f"backlash {command}: terminated (SIGTERM); {kept}"
    assert not out.exists()


@pytest.mark.slow
def test_a_signal_at_scattered_moments_of_every_command_and_backend_ends_in_one_line():
    # benchmarks/interrupt_stress.py --short: SIGINT into compare, score, evaluate and training on
    # each backend, SIGTERM into each training backend, each at a moment drawn at random (the
    # full script sends 60 and resumes every checkpoint kept).
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "interrupt_stress.py"
    completed = subprocess.run([sys.executable, str(script), "--short"], capture_output=True, text=True, timeout=540)
    assert completed.returncode == 0, (completed.stdout[-3000:], completed.stderr[-3000:])
    assert "tracebacks: 0, crashes: 0" in completed.stdout, completed.stdout


@pytest.mark.parametrize(("sig", "words", "status"), [(signal.SIGINT, "interrupted (SIGINT)", 130), (signal.SIGTERM, "terminated (SIGTERM)", 143)])
def test_a_signal_during_the_shutdown_after_a_finished_command_is_one_line(sig, words, status):
    # The interpreter's shutdown joins threads and runs exit handlers (here one that takes 5 s): a
    # signal there ends the process at once, saying that what the command wrote is complete.
    script = "import atexit, sys, time\nfrom agents import cli\natexit.register(time.sleep, 5)\nsys.argv = ['backlash', 'list']\ncli.console()\n"
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout.readline().startswith("envs:")
    time.sleep(1.0)
    process.send_signal(sig)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == status and "Traceback" not in stderr and "Exception ignored" not in stderr, stderr
    assert (
        stderr.strip().splitlines()[-1]
        == f"backlash list: {words}; nothing unfinished was kept (the command had finished: what it wrote is complete)"
    )


def test_a_finished_command_ends_before_the_interpreter_tears_its_modules_down():
    # The teardown runs with the default actions back: an object finalized there that gets a signal
    # (here it sends itself one) killed the process with no line. The command now ends before it,
    # after its exit handlers (which still run: the line printed here).
    script = (
        "import atexit, os, signal, sys, time\nfrom agents import cli\n"
        "class Late:\n    def __del__(self):\n        os.kill(os.getpid(), signal.SIGINT)\n        time.sleep(0.5)\n"
        "late = Late()\natexit.register(print, 'exit handler ran')\nsys.argv = ['backlash', 'list']\ncli.console()\n"
    )
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0 and completed.stdout.startswith("envs:"), (completed.returncode, completed.stderr[-2000:])
    assert completed.stdout.strip().splitlines()[-1] == "exit handler ran" and not completed.stderr


def test_sigterm_unwinds_past_every_except_exception():
    # A library's "except Exception:" (JAX's start-up has some) must not swallow SIGTERM, as it does not swallow Ctrl-C.
    from agents.cli import Terminated

    def swallowing():
        try:
            raise Terminated
        except Exception:
            return "swallowed"

    with pytest.raises(Terminated):
        swallowing()


def test_a_signal_during_jaxs_import_is_delivered_when_the_import_is_done():
    # jaxlib's import aborts the process when a signal's exception lands inside it: SIGINT and SIGTERM wait for its end.
    import os

    from agents.training.sbx_backend import signals_deferred

    class Arrived(Exception):
        pass

    def arrive(signum, frame):
        raise Arrived

    previous = signal.signal(signal.SIGTERM, arrive)
    try:
        with pytest.raises(Arrived):
            with signals_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.2)
                reached = True  # not interrupted inside the block
        assert reached
    finally:
        signal.signal(signal.SIGTERM, previous)


@pytest.mark.parametrize(("sig", "status", "word"), [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_a_signal_that_python_turned_into_another_error_still_ends_in_its_line(sig, status, word):
    # A SIGTERM in a class body of torch's import came out as "RuntimeError: Error calling
    # __set_name__" (its cause the signal's exception): a traceback and exit 1, once in a stress run.
    script = (
        "import os, signal, sys\nfrom agents import cli\n"
        f"class Landing:\n    def __set_name__(self, owner, name):\n        os.kill(os.getpid(), {int(sig)})\n"
        "def run(args):\n    class Imported:\n        field = Landing()\n    return 0\n"
        "cli._train = run\nsys.argv = ['backlash', 'train', '--algo', 'ppo', '--env', 'Example1-v1']\ncli.console()\n"
    )
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert completed.returncode == status, completed.stderr[-2000:]
    assert "Traceback" not in completed.stderr and completed.stderr.strip().splitlines()[-1].startswith(f"backlash train: {word} (")


def test_an_error_with_no_signal_behind_it_is_not_taken_for_one():
    from agents.cli import Terminated, _signal_behind

    try:
        try:
            raise Terminated
        except Terminated as terminated:
            raise RuntimeError("wrapped") from terminated
    except RuntimeError as error:
        assert _signal_behind(error) == signal.SIGTERM
    assert _signal_behind(ValueError("plain")) is None
    assert _signal_behind(KeyboardInterrupt()) == signal.SIGINT
