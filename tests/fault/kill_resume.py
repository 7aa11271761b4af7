#!/usr/bin/env python3
"""Kills `kickscope run` (SIGKILL) at random moments, checkpoint writes included, and resumes it (itself
killed again at random) until it finishes; the finished run must have the uninterrupted run's state hash
and byte for byte its series.csv and events.jsonl. A run killed before its first checkpoint has nothing to
resume (`run --resume` exits 1) and is started over. Usage: kill_resume.py KICKSCOPE SOURCE_DIR SECONDS [SEED].
Prints the figures: cycles, kills, kills during a checkpoint write, resumes, restarts."""

import json
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ARGS = ["--end-time", "0.4", "--set", "output.checkpoint_interval=20", "--set", "output.frame_interval=0.1",
        "--set", "probes.motion.acceleration_g=2", "--set", "probes.cfl.threshold=0.15"]


def run(command, kill_after):
    """Runs `command`; kills it after `kill_after` seconds (None: never). Returns the exit code (None when
    it was killed), its stderr and the seconds it ran."""
    start = time.monotonic()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _, err = process.communicate(timeout=kill_after)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGKILL)
        process.communicate()
        return None, "", time.monotonic() - start
    return process.returncode, err.decode(errors="replace"), time.monotonic() - start


def main():
    binary, source, budget = sys.argv[1], pathlib.Path(sys.argv[2]), float(sys.argv[3])
    rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 24)
    case = str(source / "cases" / "dam_break.json")
    work = pathlib.Path(tempfile.mkdtemp(prefix="kickscope-fault-"))
    figures = {"cycles": 0, "kills": 0, "kills_during_checkpoint_write": 0, "resumes": 0, "restarts": 0}
    failures = []
    try:
        straight = work / "straight"
        code, err, straight_seconds = run([binary, "run", case, "--out", str(straight)] + ARGS, None)
        duration = straight_seconds  # the span the random kill times are drawn from
        if code != 0:
            print(f"the straight run failed ({code}): {err}")
            return 1
        expected = {name: (straight / name).read_bytes() for name in ("series.csv", "events.jsonl")}
        expected_hash = json.loads((straight / "summary.json").read_text())["state_hash"]
        events = expected["events.jsonl"].count(b"\n")
        # Cycles until the budget is spent and at least 5 kills are in (a slow machine runs over the budget
        # for them, up to three times it).
        start = time.monotonic()
        while (time.monotonic() - start < budget or figures["kills"] < 5) and time.monotonic() - start < 3 * budget:
            figures["cycles"] += 1
            out = work / f"cycle-{figures['cycles']}"
            command = [binary, "run", case, "--out", str(out)] + ARGS
            finished = False
            for attempt in range(40):
                kill_after = rng.uniform(0.0, duration) if attempt < 3 or rng.random() < 0.5 else None
                code, err, seconds = run(command, kill_after)
                if code == 0 and attempt == 0:
                    duration = seconds  # a whole run that was not killed: the machine's pace now
                if code is None:
                    figures["kills"] += 1
                    if list((out / "checkpoints").glob("*.tmp")):
                        figures["kills_during_checkpoint_write"] += 1
                elif code == 0:
                    finished = True
                    break
                elif "no usable checkpoint" in err and not list((out / "checkpoints").glob("checkpoint-*.h5")):
                    figures["restarts"] += 1
                    shutil.rmtree(out, ignore_errors=True)
                    command = [binary, "run", case, "--out", str(out)] + ARGS
                    continue
                else:
                    failures.append(f"cycle {figures['cycles']}: exit {code}: {err.strip()}")
                    break
                if (out / "checkpoints").is_dir() and list((out / "checkpoints").glob("checkpoint-*.h5")):
                    command = [binary, "run", "--resume", str(out)]
                    figures["resumes"] += 1
                else:
                    shutil.rmtree(out, ignore_errors=True)
                    command = [binary, "run", case, "--out", str(out)] + ARGS
            if not finished:
                failures.append(f"cycle {figures['cycles']}: did not finish")
                continue
            got_hash = json.loads((out / "summary.json").read_text())["state_hash"]
            if got_hash != expected_hash:
                failures.append(f"cycle {figures['cycles']}: state hash {got_hash}, expected {expected_hash}")
            for name, content in expected.items():
                if (out / name).read_bytes() != content:
                    failures.append(f"cycle {figures['cycles']}: {name} differs from the straight run's")
            shutil.rmtree(out, ignore_errors=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"straight run {straight_seconds:.1f} s, {events} events, state hash {expected_hash}")
    print(", ".join(f"{key} {value}" for key, value in figures.items()))
    if figures["kills"] < 5:
        failures.append("fewer than 5 kills in three times the budget: too few to say anything")
    for failure in failures:
        print("FAILED:", failure)
    print(f"fault: {figures['cycles'] - len(failures)} passed, {len(failures)} failed")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
