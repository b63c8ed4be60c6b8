#!/usr/bin/env python3
"""Benchmark of `ema_twin record` on the twin's full 1 kHz output.

    .venv/bin/python scripts/bench_record.py [--seconds 20] [--domain 77]

Starts `ema_twin run` (realtime, every suite topic at node.publish_rate = 1 kHz)
and `ema_twin record --stats --duration S` on its topics (own namespace and
ROS_DOMAIN_ID), then reports:

* loss: each state topic carries one message per 1 ms sample; the stamps of
  `/joint_states`, `/ema/currents`, ... are k*Ts, so every sample missing between
  the first and the last one recorded is a lost message (by the publisher or the
  recorder); the recorder's counts per topic are printed too;
* cost: the recorder's CPU time (user + system, /proc/self/stat) over its wall
  time, as a fraction of one core.

Needs the release binary (`cargo build --release -p ema_twin`).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

REPO = Path(__file__).resolve().parents[1]
EXE = REPO / "target" / "release" / "ema_twin"
STATE = ["joint_states", "ema/currents", "ema/stator_temperature", "ema/monitor_flags"]


def wait_for(path: Path, text: str, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while text not in path.read_text(errors="replace"):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit(f"{proc.args[1]} did not print {text!r}: {path.read_text()[-2000:]}")
        time.sleep(0.05)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--domain", type=int, default=77)
    a = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_DISTRO="jazzy")
    ns = "/bench"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        twin_out = tmp / "twin.out"
        rec_out = tmp / "rec.out"
        bag = tmp / "bench"
        with open(twin_out, "w") as to, open(tmp / "twin.err", "w") as te:
            twin = subprocess.Popen([EXE, "run", "--ros-args", "-r", f"__ns:={ns}"], stdout=to,
                                    stderr=te, env=env, start_new_session=True)
        try:
            wait_for(twin_out, "ema_twin: ready", twin, 20)
            with open(rec_out, "w") as ro, open(tmp / "rec.err", "w") as re_:
                rec = subprocess.Popen([EXE, "record", "-o", bag, "--stats", "--duration",
                                        str(a.seconds), "--ros-args", "-r", f"__ns:={ns}"],
                                       stdout=ro, stderr=re_, env=env, start_new_session=True)
            rc = rec.wait(a.seconds + 60)
            if rc != 0:
                raise SystemExit(f"recorder failed ({rc}): {(tmp / 'rec.err').read_text()}")
        finally:
            os.killpg(twin.pid, signal.SIGINT)
            twin.wait(10)
        stats = json.loads(rec_out.read_text().strip().splitlines()[-1])
        store = get_typestore(Stores.EMPTY)
        lost = {}
        with Reader(bag) as r:
            types = {}
            for c in r.connections:
                types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
            store.register(types)
            stamps: dict[str, list[int]] = {}
            dropped = []
            for c, _, raw in r.messages():
                if c.topic == f"{ns}/diagnostics":
                    m = store.deserialize_cdr(raw, c.msgtype)
                    for st in m.status:
                        for kv in st.values:
                            if kv.key == "snapshots_dropped":
                                dropped.append(int(kv.value))
                if c.topic.removeprefix(ns + "/") in STATE:
                    m = store.deserialize_cdr(raw, c.msgtype)
                    stamps.setdefault(c.topic, []).append(
                        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
        for topic, s in sorted(stamps.items()):
            expected = round((max(s) - min(s)) / 1e6) + 1
            lost[topic] = {"recorded": len(s), "expected_from_stamps": expected,
                           "lost": expected - len(set(s))}
        # Samples the twin itself dropped (its publishing task behind; from /diagnostics):
        # those are not the recorder's loss.
        twin_dropped = (max(dropped) - min(dropped)) if dropped else None
        report = {"seconds": a.seconds, "recorder": stats, "state_topics": lost,
                  "twin_snapshots_dropped_while_recording": twin_dropped}
        print(json.dumps(report, indent=2))
        frac = stats.get("cpu_fraction_of_one_core")
        total_lost = sum(v["lost"] for v in lost.values())
        print(f"\nrecorded {stats['messages']} messages in {stats['wall_s']:.1f} s "
              f"({stats['messages'] / stats['wall_s']:.0f} msg/s); lost {total_lost} "
              f"(twin dropped {twin_dropped} snapshots of 4 messages each); "
              f"recorder CPU {100 * frac:.1f} % of one core" if frac is not None else "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
