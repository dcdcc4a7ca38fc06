#!/usr/bin/env python
"""A sweep that always finishes: 10,000 short runs on 2 local workers, one run that kills its worker
every time, the driver killed with SIGKILL mid-sweep and resumed once; then the same sweep uninterrupted.

    nice -n 10 python scripts/sweep_chaos.py [--runs 10000] [--duration 0.02] [--out docs/studies/sweep_chaos.md]
    nice -n 10 python scripts/sweep_chaos.py --ray   # the same on a 2-raylet Ray cluster on loopback

It checks (and the report states) that the chaotic sweep ends with runs-1 completed/diverged rows and 1
``failed`` row, that no worker outlives the killed driver, that ``--resume`` after the end has nothing
to do, and that its table is the uninterrupted sweep's table, wall time aside. The crash is asked for
through ``FUZZY_MUJOCO_TEST_CRASH`` (the environment only; no config or spec can ask for it).

With ``--ray`` it starts ``ray start --head`` and a second raylet (``ray start --address``) on
127.0.0.1 with one CPU each, runs the sweep there, and mid-sweep kills one Ray worker running a batch
and then the second raylet; the sweep must still end with the same table.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

CRASH_RUN = 4321  # or 43 % of the runs when there are fewer


def _spec(runs: int, duration: float) -> dict:
    return {"base": "paper/ex1_controller1", "overrides": [f"sim.duration={duration}"],
            "samples": {"n": runs, "seed": 2009, "plant.params.me": {"uniform": [1.0, 4.0]}}}


def _cli(*args: str, env: dict | None = None, **kw) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "fuzzy_mujoco", "sweep", *args, "--quiet"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, **kw)


def _table(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("wall_time_s")
    return rows


def _lines(path: Path) -> int:
    try:
        with open(path, "rb") as f:
            return sum(1 for _ in f)
    except OSError:
        return 0


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def _wait_rows(path: Path, n: int, proc: subprocess.Popen, timeout: float = 3600) -> None:
    t0 = time.time()
    while _lines(path) < n:
        if proc.poll() is not None:
            raise RuntimeError(f"the sweep ended before {n} rows: {proc.stderr.read() if proc.stderr else ''}")
        if time.time() - t0 > timeout:
            raise RuntimeError("timed out waiting for rows")
        time.sleep(0.2)


def local(tmp: Path, runs: int, duration: float, report: list[str]) -> None:
    spec = tmp / "chaos.yaml"
    spec.write_text(yaml.safe_dump(_spec(runs, duration)))
    env = {"FUZZY_MUJOCO_TEST_CRASH": f"{CRASH_RUN}:kill"}
    out = tmp / "chaos"
    t0 = time.perf_counter()
    proc = _cli(str(spec), "--out", str(out), "--workers", "2", env=env)
    _wait_rows(out / "results.csv", runs // 2, proc)
    workers = _children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    t_kill = time.perf_counter()
    while any(_alive(w) for w in workers) and time.perf_counter() - t_kill < 10:
        time.sleep(0.05)
    orphans = [w for w in workers if _alive(w)]
    kept = _lines(out / "results.csv") - 1
    report.append(f"- driver SIGKILLed after {t_kill - t0:.1f} s with {kept} rows on disk; its {len(workers)} "
                  f"workers gone {'within ' + format(time.perf_counter() - t_kill, '.2f') + ' s' if not orphans else 'NOT: ' + str(orphans)}")
    resumed = _cli("--resume", str(out), "--workers", "2", env=env)
    _, err = resumed.communicate()
    wall = time.perf_counter() - t0
    report.append(f"- `--resume` exit {resumed.returncode} (3 = finished with failures); whole chaotic sweep "
                  f"{wall:.1f} s wall (kill and restart included)")
    again = _cli("--resume", str(out), "--workers", "2", env=env)
    _, err2 = again.communicate()
    report.append(f"- a second `--resume`: exit {again.returncode}, notices: {err2.strip() or 'none'}")
    ref = tmp / "whole"
    t1 = time.perf_counter()
    whole = _cli(str(spec), "--out", str(ref), "--workers", "2", env=env)
    whole.communicate()
    report.append(f"- the same sweep uninterrupted: exit {whole.returncode}, {time.perf_counter() - t1:.1f} s wall")
    _compare(out, ref, runs, report)


def _compare(out: Path, ref: Path, runs: int, report: list[str], mask_failed: bool = False) -> None:
    rows, whole = _table(out), _table(ref)
    said = [r["message"] for r in rows if r["status"] == "failed"]
    if mask_failed:  # Ray names a worker's death in its own words; the local reference in the kernel's
        for r in rows + whole:
            if r["status"] == "failed":
                r["message"] = "(the worker running it died 2 times: ...)"
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    failed = [r for r in rows if r["status"] == "failed"]
    report.append(f"- rows: {len(rows)} of {runs}, runs distinct: {len({r['run'] for r in rows}) == len(rows)}, "
                  f"counts: {counts}")
    report.append(f"- failed: run {', '.join(r['run'] for r in failed)}: \"{said[0] if said else ''}\"")
    report.append(f"- the table equals the uninterrupted sweep's, wall time aside: **{rows == whole}**")
    ok = rows == whole and len(failed) == 1 and failed[0]["run"] == str(CRASH_RUN) and len(rows) == runs
    report.append(f"- verdict: {'PASS' if ok else 'FAIL'}")


def _ray_start(*args: str) -> None:
    subprocess.run(["ray", "start", *args, "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
                    "--disable-usage-stats"], check=True, capture_output=True, text=True, timeout=180)


def _pids(pattern: str) -> list[int]:
    out = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout
    return sorted(int(p) for p in out.split())


def _stop_cluster(temp: str) -> None:
    """Kill this cluster's processes, by id (never `ray stop`, which stops every Ray on the machine)."""
    for pid in _pids(temp):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def ray_cluster(tmp: Path, runs: int, duration: float, report: list[str]) -> None:
    port = "6391"
    env = {"FUZZY_MUJOCO_TEST_CRASH": f"{CRASH_RUN}:kill", "RAY_USAGE_STATS_ENABLED": "0"}
    os.environ.update(env)  # the raylets' workers inherit it from `ray start`
    temp = f"/tmp/rc{os.getpid()}"  # short: Ray's socket paths live below it
    try:
        _ray_start("--head", "--port", port, "--temp-dir", temp, "--include-dashboard", "false")
        head_raylets = _pids(f"raylet/raylet .*{temp}")
        _ray_start("--address", f"127.0.0.1:{port}")
        second = [p for p in _pids(f"raylet/raylet .*{temp}") if p not in head_raylets]
        spec = tmp / "chaos.yaml"
        spec.write_text(yaml.safe_dump(_spec(runs, duration)))
        out = tmp / "ray"
        t0 = time.perf_counter()
        proc = _cli(str(spec), "--out", str(out), "--workers", "2", "--backend", "ray",
                    "--ray-address", f"127.0.0.1:{port}", env=env)
        _wait_rows(out / "results.csv", runs // 4, proc)
        batch = [str(w) for r in head_raylets + second for w in _children(r) if "_ray_batch" in _cmdline(w)]
        if batch:
            os.kill(int(batch[0]), signal.SIGKILL)
        report.append(f"- killed a Ray worker running a batch (pid {batch[0] if batch else 'none found'}) at "
                      f"{time.perf_counter() - t0:.1f} s")
        _wait_rows(out / "results.csv", runs // 2, proc)
        for pid in second:
            os.kill(pid, signal.SIGKILL)
        report.append(f"- killed the second raylet (pid {second}) at {time.perf_counter() - t0:.1f} s")
        _, err = proc.communicate()
        report.append(f"- the sweep exit {proc.returncode}, {time.perf_counter() - t0:.1f} s wall")
        ref = tmp / "whole"
        whole = _cli(str(spec), "--out", str(ref), "--workers", "2", env=env)
        whole.communicate()
        report.append("- the reference is the same sweep on 2 local workers (tables do not depend on the backend); "
                      "the failed row's message is compared up to the words naming how the worker died")
        _compare(out, ref, runs, report, mask_failed=True)
    finally:
        _stop_cluster(temp)
        shutil.rmtree(temp, ignore_errors=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--duration", type=float, default=0.02, help="sim.duration of each run (s)")
    ap.add_argument("--ray", action="store_true", help="on a 2-raylet Ray cluster instead of local workers")
    ap.add_argument("--out", default=None, help="append the report to this Markdown file")
    args = ap.parse_args()
    global CRASH_RUN
    CRASH_RUN = min(CRASH_RUN, args.runs * 43 // 100)
    report = [f"## {'Ray cluster (2 raylets, loopback)' if args.ray else '2 local workers'}: {args.runs} runs "
              f"of sim.duration = {args.duration} s, run {CRASH_RUN} kills its worker every time",
              "", f"- load before: {os.getloadavg()[0]:.2f} (2 cores, shared)"]
    with tempfile.TemporaryDirectory() as tmp:
        (ray_cluster if args.ray else local)(Path(tmp), args.runs, args.duration, report)
    report.append(f"- load after: {os.getloadavg()[0]:.2f}")
    text = "\n".join(report) + "\n"
    print(text)
    if args.out:
        with open(args.out, "a") as f:
            f.write(text + "\n")
    return 0 if "verdict: PASS" in text else 1


if __name__ == "__main__":
    sys.exit(main())
