#!/usr/bin/env python3
"""SIGKILL -> replacement ready, measured through `lab` (issue 20, goal 5).

Runs scenarios/hover.toml for a long time in lockstep under LAB (a `lab`
binary), SIGKILLs the drone from outside N times, 0.3 s apart, and times each
kill until the replacement's `ready` event appears in the run's events.jsonl
(polled every 0.5 ms, so the figure includes up to that much polling). The
restart period is 1 ms, so that every kill is the first of its run of restarts.

    python3 tests/scripts/kill_recovery.py target/release/lab 20
"""

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    lab, kills = sys.argv[1], int(sys.argv[2])
    root = Path(__file__).resolve().parents[2]
    text = (
        (root / "scenarios" / "hover.toml")
        .read_text()
        .replace("duration_s = 20.0", "duration_s = 100000.0")
        .replace("restart_period_s = 10.0", "restart_period_s = 0.001")
        .replace("max_restarts = 3", "max_restarts = 1000")
    )
    with tempfile.TemporaryDirectory() as tmp:
        scenario, out = Path(tmp) / "kills.toml", Path(tmp) / "run"
        scenario.write_text(text)
        run_id = f"kr{os.getpid()}"
        lab_process = subprocess.Popen(
            [lab, "run", str(scenario), "--quiet", "--run-id", run_id, "--out", str(out)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

        def events():
            try:
                lines = (out / "events.jsonl").read_text().splitlines()
                return [json.loads(line) for line in lines if line.strip()]
            except (FileNotFoundError, json.JSONDecodeError):
                return []

        def drone(kind):
            return [e for e in events() if e.get("process") == "qdrone" and e.get("event") in kind]

        while not drone(("ready",)):
            time.sleep(0.001)
        times_ms = []
        for _ in range(kills):
            time.sleep(0.3)
            ready = len(drone(("ready",)))
            pid = drone(("start", "restart"))[-1]["pid"]
            start = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            while len(drone(("ready",))) <= ready:
                time.sleep(0.0005)
            times_ms.append((time.monotonic() - start) * 1e3)
        lab_process.send_signal(signal.SIGTERM)
        lab_process.wait()
    times_ms.sort()
    print(
        f"{kills} SIGKILLs, kill -> replacement ready (ms): median "
        f"{statistics.median(times_ms):.1f}, min {times_ms[0]:.1f}, max {times_ms[-1]:.1f}"
    )


if __name__ == "__main__":
    main()
