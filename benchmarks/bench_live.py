# SPDX-License-Identifier: Apache-2.0
"""What ``coloco launch --live`` costs the run: RTF (over the ticking phase, ``summary.json``'s ``rtf``) of a
short full-order scenario as processes, without ``--live``, with ``--live`` and no viewer, and with
``--live`` and a Foxglove client (the npm ``@foxglove/ws-protocol`` of tests/foxglove_client/) subscribed to
every channel for the whole run. The three are run back to back, interleaved, ``--repeat`` times; the
figures and the ratios to the run without ``--live`` are printed side by side (never asserted).

    python benchmarks/bench_live.py [--repeat 3] [--domains 4]
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "tests/foxglove_client"
MODES = ("off", "live", "live+client")


def scenario(tmp: Path, domains: int) -> Path:
    data = yaml.safe_load((ROOT / "deploy/scenarios/full-n2.yaml").read_text())
    data["domains"] = domains
    path = tmp / "full-n2-bench.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _client(url: str, result: dict) -> None:
    """Subscribe to every channel until the server closes (the run ended); the report into ``result``."""
    run = subprocess.run(["node", "client.mjs", url, "ALL", "600"], cwd=CLIENT, capture_output=True, text=True)
    result.update(json.loads(run.stdout) if run.returncode == 0 and run.stdout else {"error": run.stderr})


def one_run(path: Path, out: Path, mode: str) -> dict:
    cmd = [sys.executable, "-m", "coloco", "launch", str(path), "--out", str(out), "--no-plots", "--quiet"]
    if mode != "off":
        cmd = [*cmd[:-1], "--live", "0"]  # not quiet: the URL is on stderr
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    report: dict = {}
    clients: list[threading.Thread] = []
    assert proc.stderr is not None
    for line in proc.stderr:
        if line.startswith("live view on ") and mode == "live+client":
            url = line.split(" on ", 1)[1].split()[0].rstrip(":")
            clients.append(threading.Thread(target=_client, args=(url, report), daemon=True))
            clients[-1].start()
    proc.wait()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    run_cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)  # the launch and its children
    for c in clients:
        c.join(60)
    if not (out / "summary.json").exists():
        sys.exit(f"{mode}: the launch wrote no summary (exit status {proc.returncode})")
    summary = json.loads((out / "summary.json").read_text())
    live = summary.get("live", {})
    received = sum(t.get("received", 0) for t in report.get("topics", {}).values())
    return {"rtf": summary["rtf"], "ticking_s": summary["ticking_wall_s"], "ok": summary["ok"],
            "dropped": live.get("dropped"), "forwarded": live.get("forwarded"), "client_messages": received,
            "live_cpu_s": live.get("cpu_s"), "feed_cpu_s": live.get("feed_cpu_s"),
            "run_cpu_s": run_cpu if mode != "live+client" else None}  # with a client: its CPU may be in it


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--domains", type=int, default=4)
    args = parser.parse_args()
    if shutil.which("node") is None or not (CLIENT / "node_modules/@foxglove/ws-protocol").is_dir():
        sys.exit("needs node and `npm ci` in tests/foxglove_client")
    runs: dict[str, list[dict]] = {m: [] for m in MODES}
    with tempfile.TemporaryDirectory() as tmp:
        path = scenario(Path(tmp), args.domains)
        for k in range(args.repeat):
            for mode in MODES:
                t0 = time.perf_counter()
                r = one_run(path, Path(tmp) / f"{mode}-{k}", mode)
                runs[mode].append(r)
                print(f"repeat {k + 1} {mode:<12} RTF {r['rtf']:.3f}  ticking {r['ticking_s']:.1f} s  "
                      f"ok {r['ok']}  forwarded {r['forwarded']}  dropped {r['dropped']}  CPU s live/feed "
                      f"{r['live_cpu_s']}/{r['feed_cpu_s']}  launch CPU {r['run_cpu_s'] or 0:.1f} s  "
                      f"client got {r['client_messages']}  ({time.perf_counter() - t0:.0f} s)", flush=True)
    base = statistics.median(r["rtf"] for r in runs["off"])
    print(f"\nfull-n2, {args.domains} domains, processes, {args.repeat} interleaved repeats; median RTF (ratio to off)")
    for mode in MODES:
        rtfs = [r["rtf"] for r in runs[mode]]
        med = statistics.median(rtfs)
        print(f"  {mode:<12} {med:.3f}  (range {min(rtfs):.3f}–{max(rtfs):.3f})  ratio {med / base:.3f}")
    cpu = {m: statistics.median(r["run_cpu_s"] for r in runs[m]) for m in MODES[:2]}
    print(f"  CPU of the whole launch (all its processes, start-up included), median: off {cpu['off']:.1f} s, "
          f"live {cpu['live']:.1f} s, ratio {cpu['live'] / cpu['off']:.3f}")
    for mode in MODES[1:]:
        pairs = [runs[mode][k]["rtf"] / runs["off"][k]["rtf"] for k in range(args.repeat)]
        print(f"  {mode:<12} per repeat, to that repeat's off run: {', '.join(f'{p:.3f}' for p in pairs)}")


if __name__ == "__main__":
    main()
