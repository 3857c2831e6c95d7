"""Ctrl-C and SIGTERM at scattered moments of every long command: each must end in one line.

Usage: ``python benchmarks/interrupt_stress.py [--signals N] [--jobs J] [--seed S] [--short]``

First each command runs once to its end, unsignalled, to measure how long it lasts. Then ``N``
signals (default 60) go out, each to a fresh run of one command at a moment drawn uniformly between
0.2 s and that command's duration: SIGINT into ``compare``, ``score``, ``evaluate`` and ``train`` on
each backend (``sb3``, ``sbx``, ``jax``), and SIGTERM into each training backend. A run passes when

- it exits 130 (SIGINT) or 143 (SIGTERM), and its last line on stderr is the command's one line;
- stderr holds no traceback, no "Exception ignored", no crash report, and it did not die of a signal;
- nothing unfinished looks finished: no output folder, no staging folder, no lock file, except a
  training run's partial folder when the line says it kept a checkpoint, which must then resume:
  the same command, run again, finishes from it (checked for every such run unless ``--short``);
- none of its worker processes outlives it.

A run that ended before its signal was sent is counted apart (not a signal). The script prints the
counts and every failure, and exits 1 if any run failed. ``--short`` is what the test suite runs
(``tests/test_interrupts.py``): 9 signals, one per command and signal, at moments drawn up to
:data:`TYPICAL` (no unsignalled runs), and no resume checks.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import yaml

BACKLASH = str(Path(sys.executable).parent / "backlash")
ARM = "backlash_envs/RobotArm-v1"
TRAINING_ID = "backlash_envs/RobotArmRandomized-v1"
#: A training run of a few seconds with four checkpoints (one per validation point).
TINY = {
    "policy": "MlpPolicy",
    "n_timesteps": 800,
    "learning_starts": 100,
    "buffer_size": 5000,
    "batch_size": 32,
    "validation_scenarios": 1,
    "validation_interval": 200,
    "policy_kwargs": "dict(net_arch=[16, 16])",
}
#: Each command's words (``--out`` is added where the command writes a folder).
COMMANDS: dict[str, list[str]] = {
    "compare": ["compare", "--envs", ARM, "--policies", "pid", "scheme1", "--scenarios", "2", "--no-progress"],
    "score": ["score", "scheme1", "--envs", ARM, "--splits", "test", "input_delay", "sensor_noise", "--scenarios", "4", "--no-progress"],
    "evaluate": ["evaluate", "--envs", ARM, "--policies", "pid", "scheme1", "--scenarios", "4", "--no-progress"],
    "train-sb3": ["train", "--algo", "sac", "--backend", "sb3", "--env", TRAINING_ID, "--no-progress"],
    "train-sbx": ["train", "--algo", "sac", "--backend", "sbx", "--env", TRAINING_ID, "--no-progress"],
    "train-jax": ["train", "--algo", "sac", "--backend", "jax", "--env", TRAINING_ID, "--no-progress"],
}
#: Each command's duration with two running at once on a 2-core machine, s (``--short`` draws up to it).
TYPICAL = {"compare": 20.0, "score": 22.0, "evaluate": 15.0, "train-sb3": 25.0, "train-sbx": 25.0, "train-jax": 25.0}
WRITES = {"compare", "score", "train-sb3", "train-sbx", "train-jax"}
#: The signals each command is sent.
SIGNALS = {name: [signal.SIGINT] + ([signal.SIGTERM] if name.startswith("train") else []) for name in COMMANDS}
MESSAGE = {signal.SIGINT: ("interrupted (SIGINT)", 130), signal.SIGTERM: ("terminated (SIGTERM)", 143)}
BAD_WORDS = ("Traceback", "Exception ignored", "Segmentation fault", "Fatal Python error", "core dumped")


def argv_of(name: str, folder: Path) -> list[str]:
    """The command line of ``name`` writing into ``folder`` (its tiny hyperparameters there too)."""
    argv = [BACKLASH, *COMMANDS[name]]
    if name.startswith("train"):
        hyperparams = folder / "tiny.yml"
        hyperparams.write_text(yaml.safe_dump({TRAINING_ID: TINY}))
        argv += ["--hyperparams", str(hyperparams)]
    return argv + (["--out", str(folder / "out")] if name in WRITES else [])


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``, and theirs (Linux's /proc)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, frontier = [], [pid]
    while frontier:
        below = [child for child, parent in parents.items() if parent in frontier]
        found += below
        frontier = below
    return found


def alive(pid: int, within: float) -> bool:
    """Whether ``pid`` still runs (not a zombie) after waiting up to ``within`` s for it to end."""
    deadline = time.time() + within
    while time.time() < deadline:
        try:
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                return False
        except OSError:
            return False
        time.sleep(0.05)
    return True


def run(name: str, folder: Path, sig: signal.Signals | None = None, at: float = 0.0) -> dict:
    """One run of ``name``; with ``sig``, sent ``at`` s after the start if the run is still going."""
    argv = argv_of(name, folder)
    start = time.perf_counter()
    # A crash prints its stacks (faulthandler), so that a failure says where it happened.
    environment = dict(os.environ, PYTHONFAULTHANDLER="1")
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=folder, env=environment)
    workers: list[int] = []
    sent = False
    if sig is not None:
        while time.perf_counter() - start < at and process.poll() is None:
            workers = sorted(set(workers) | set(children(process.pid)))
            time.sleep(min(0.05, max(0.0, at - (time.perf_counter() - start))))
        if process.poll() is None:
            workers = sorted(set(workers) | set(children(process.pid)))
            process.send_signal(sig)
            sent = True
    _, stderr = process.communicate(timeout=600)
    return {
        "name": name,
        "signal": None if sig is None else sig.name,
        "at": round(at, 2),
        "sent": sent,
        "status": process.returncode,
        "seconds": time.perf_counter() - start,
        "stderr": stderr,
        "workers": workers,
        "argv": argv,
        "folder": folder,
    }


def problems(result: dict) -> list[str]:
    """What is wrong with a signalled run's ending (empty: nothing)."""
    sig = signal.Signals[result["signal"]]
    words, status = MESSAGE[sig]
    command = COMMANDS[result["name"]][0]
    stderr, folder = result["stderr"], result["folder"]
    found = []
    if result["status"] != status:
        found.append(f"exit {result['status']} (expected {status})")
    if any(word in stderr for word in BAD_WORDS):
        found.append("stderr holds " + ", ".join(word for word in BAD_WORDS if word in stderr))
    lines = stderr.strip().splitlines()
    last = lines[-1] if lines else ""
    if not last.startswith(f"backlash {command}: {words}; nothing unfinished was kept"):
        found.append(f"last line {last!r}")
    if (folder / "out").exists():
        found.append("the output folder exists")
    if list(folder.glob(".*.lock")):
        found.append("a lock file is left")
    staging = folder / ".out.partial"
    kept = "but the last checkpoint" in last
    if staging.exists() and not kept:
        found.append("a staging folder is left though no checkpoint was said to be kept")
    if kept and not (staging / "checkpoint" / "state.json").is_file():
        found.append("a checkpoint was said to be kept, but there is none")
    if alive_workers := [pid for pid in result["workers"] if alive(pid, within=10.0)]:
        found.append(f"worker processes {alive_workers} outlived it")
    return found


def resumes(result: dict) -> list[str]:
    """Whether a run that kept a checkpoint finishes from it when run again (empty: it does)."""
    state = json.loads((result["folder"] / ".out.partial" / "checkpoint" / "state.json").read_text())
    again = subprocess.run(result["argv"], capture_output=True, text=True, cwd=result["folder"], timeout=600)
    said = f"from its checkpoint at step {state['num_timesteps']} of {TINY['n_timesteps']}"
    if again.returncode != 0 or said not in again.stderr or not (result["folder"] / "out" / "model.zip").is_file():
        return [f"did not resume: exit {again.returncode}, {again.stderr.strip().splitlines()[-1:]!r}"]
    return []


def measured(pool: ThreadPoolExecutor, commands: list[str], root: Path) -> dict[str, float] | None:
    """Each command's duration, run once to its end unsignalled (``None``, said why, if one failed)."""
    for name in commands:
        (root / f"reference-{name}").mkdir()
    lasting = {name: pool.submit(run, name, root / f"reference-{name}") for name in commands}
    durations = {}
    for name, future in lasting.items():
        result = future.result()
        if result["status"] != 0:
            print(f"{name}: the unsignalled run failed (exit {result['status']}):\n{result['stderr'][-2000:]}", file=sys.stderr)
            return None
        durations[name] = result["seconds"]
    return durations


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--signals", type=int, default=60, help="signals to send (default 60)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="the moments' seed (default 0)")
    parser.add_argument("--only", nargs="+", choices=list(COMMANDS), help="these commands only (default: every one)")
    parser.add_argument("--short", action="store_true", help="9 signals, no unsignalled runs, no resume checks: the test suite's version")
    args = parser.parse_args(argv)
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        # Started in the background (``&``): the runs would inherit an ignored SIGINT.
        signal.signal(signal.SIGINT, signal.default_int_handler)
    commands = args.only or list(COMMANDS)
    count = sum(len(SIGNALS[name]) for name in commands) if args.short else args.signals
    root = Path(tempfile.mkdtemp(prefix="interrupt-stress-"))
    rng = random.Random(args.seed)
    try:
        with ThreadPoolExecutor(args.jobs) as pool:
            # Each command's duration, unsignalled (the moments are drawn up to it).
            durations = {name: TYPICAL[name] for name in commands} if args.short else measured(pool, commands, root)
            if durations is None:
                return 1
            print(
                ("typical durations: " if args.short else "durations, unsignalled: ")
                + ", ".join(f"{name} {seconds:.1f} s" for name, seconds in durations.items()),
                flush=True,
            )
            pairs = [(name, sig) for name in commands for sig in SIGNALS[name]]
            trials = []
            for index in range(count):
                name, sig = pairs[index % len(pairs)]  # every pair in turn, the moments drawn at random
                folder = root / f"trial{index}"
                folder.mkdir()
                trials.append(pool.submit(run, name, folder, sig, rng.uniform(0.2, durations[name])))
            results = [future.result() for future in trials]
        failures, early, kept = [], 0, 0
        for result in results:
            if not result["sent"]:
                early += 1
                continue
            found = problems(result)
            if not found and "but the last checkpoint" in result["stderr"]:
                kept += 1
                if not args.short:
                    found = resumes(result)
            if found:
                failures.append((result, found))
        sent = len(results) - early
        print(
            f"signals sent: {sent} (SIGINT {sum(r['sent'] and r['signal'] == 'SIGINT' for r in results)}, "
            f"SIGTERM {sum(r['sent'] and r['signal'] == 'SIGTERM' for r in results)}); runs that ended before their signal: {early}"
        )
        for name in commands:
            mine = [r for r in results if r["name"] == name and r["sent"]]
            bad = sum(1 for r, _ in failures if r["name"] == name)
            moments = ", ".join(f"{r['at']:.1f}" for r in sorted(mine, key=lambda r: r["at"]))
            print(f"  {name:10s} {len(mine):3d} signals, {bad} failed; at s: {moments}")
        print(
            f"clean endings: {sent - len(failures)} of {sent}; checkpoints kept: {kept}"
            + ("" if args.short else f", every one resumed: {not any('resume' in ' '.join(f) for _, f in failures)}")
        )
        print(
            f"tracebacks: {sum(any('Traceback' in p or 'Exception ignored' in p for p in found) for _, found in failures)}, "
            f"crashes: {sum(result['status'] is not None and result['status'] < 0 for result, _ in failures)}"
        )
        for result, found in failures:
            print(f"FAILED {result['name']} {result['signal']} at {result['at']} s: {'; '.join(found)}\n{result['stderr'][-1500:]}", file=sys.stderr)
        return 1 if failures else 0
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    raise SystemExit(main())
