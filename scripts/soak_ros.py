#!/usr/bin/env python3
"""Soak of the EMA node suite over real ROS 2 (rclpy): a benchmark, not a test.

Run with the venv's python after ``cargo build --release -p ema_twin -p ema_monitor``::

    nice .venv/bin/python scripts/soak_ros.py                    # 1 h (the reference run)
    .venv/bin/python scripts/soak_ros.py --duration 180          # a 3 min check
    .venv/bin/python scripts/soak_ros.py --duration 600 --json   # one JSON object at the end

What runs (each process started and stopped here, on a free ROS_DOMAIN_ID):
the twin ``ema_twin run`` in real time with ``node.publish_rate`` 1 kHz, the
monitor ``ema_monitor`` on its topics (both in namespace ``/soak``), and this
rclpy process subscribed to ``/soak/joint_states`` and
``/soak/ema_monitor/monitor_flags`` (reliable, keep-last 10000, read as
serialized messages of which only the header stamp is decoded, so the
receiver keeps up on a loaded machine) and to ``/soak/diagnostics``.

What it measures:

* delivery of each stream: the twin stamps sample ``n`` at ``t0 + n / rate``
  and the monitor stamps its flags with the input stamp, so the received
  stamps give the sequence; delivery = received / expected over the stamp
  span, counted incrementally (no per-sample storage);
* VmRSS of both nodes from ``/proc/<pid>/status`` every ``--rss-interval`` s;
  the growth is measured after the first ``--warmup`` s (allocator pools,
  DDS discovery and history buffers fill in the first seconds): the last
  sample minus the sample at ``--warmup``, the largest excursion above it, and
  the least-squares slope [KiB/h];
* CPU of both nodes and the twin's own counters (``late_publishes``,
  ``snapshots_dropped``) from its diagnostics.

A row is printed every ``--interval`` s (stderr, so a long run can be
watched); at the end a table (or ``--json``). With ``--smaps`` the
``/proc/<pid>/smaps`` mappings whose RSS grew most between the warm-up and
the end are listed, to find the cause of a growth. Exit status 0 when every
target holds (delivery >= 99.99 % on both streams, RSS growth < 1 MiB for
both nodes), 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import struct
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_ros import RELEASE, Node, Reader, qos, ros_session, slope, twin_values  # noqa: E402

DELIVERY_TARGET = 99.99  # [%]
DEPTH = 10000  # reader history: 10 s of a 1 kHz stream survives a stalled receiver


class RawReader(Reader):
    """A reader of serialized messages: only the header stamp is decoded, so the
    receiver costs a few us a message and keeps up on a loaded machine."""

    def __init__(self, node, msg_type, topic: str, qos_profile):
        from rclpy.impl.implementation_singleton import rclpy_implementation as impl
        self.sub = node.create_subscription(msg_type, topic, lambda _m: None, qos_profile, raw=True)
        self.wait_set = impl.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)

    def stamp_ns(self) -> int | None:
        """The header stamp [ns] of the next message, or None."""
        data = self.take()
        if data is None:
            return None
        # CDR: 4-byte encapsulation header, then std_msgs/Header.stamp (int32 sec, uint32 nanosec).
        order = "<" if data[1] == 1 else ">"
        sec, nanosec = struct.unpack_from(order + "iI", data, 4)
        return sec * 1_000_000_000 + nanosec
RSS_GROWTH_TARGET_KIB = 1024.0


class Stream:
    """Delivery of a stream whose stamps advance by one period per sample."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.first: int | None = None
        self.last: int | None = None
        self.received = 0
        self.missing = 0
        self.gaps = 0
        self.out_of_order = 0

    def add(self, stamp_ns: int) -> None:
        if self.last is None:
            self.first = self.last = stamp_ns
            self.received = 1
            return
        step = round((stamp_ns - self.last) / self.period_ns)
        if step <= 0:
            self.out_of_order += 1  # a duplicate or a late one: not counted twice
            return
        if step > 1:
            self.gaps += 1
            self.missing += step - 1
        self.received += 1
        self.last = stamp_ns

    @property
    def expected(self) -> int:
        return 0 if self.first is None else round((self.last - self.first) / self.period_ns) + 1

    @property
    def delivery_percent(self) -> float:
        return 100.0 * self.received / self.expected if self.expected else math.nan

    def summary(self) -> dict:
        return {"received": self.received, "expected": self.expected, "missing": self.missing,
                "gaps": self.gaps, "out_of_order": self.out_of_order,
                "delivery_percent": self.delivery_percent}


def smaps(pid: int) -> dict[str, int]:
    """RSS [KiB] per mapping (start address + name) of ``/proc/<pid>/smaps``."""
    out: dict[str, int] = {}
    key = None
    try:
        for line in open(f"/proc/{pid}/smaps"):
            if re.match(r"^[0-9a-f]+-[0-9a-f]+ ", line):
                parts = line.split()
                key = f"{parts[0].split('-')[0]} {parts[5] if len(parts) > 5 else '[anon]'}"
            elif line.startswith("Rss:") and key is not None:
                out[key] = out.get(key, 0) + int(line.split()[1])
    except OSError:
        pass
    return out


def smaps_growth(before: dict[str, int], after: dict[str, int], top: int = 8) -> list[tuple[str, int]]:
    diff = {k: after.get(k, 0) - before.get(k, 0) for k in set(before) | set(after)}
    return sorted(((k, v) for k, v in diff.items() if v), key=lambda kv: -abs(kv[1]))[:top]


class RssTrack:
    """VmRSS samples of one process, and its growth after the warm-up."""

    def __init__(self, proc: Node):
        self.proc = proc
        self.samples: list[tuple[float, int]] = []  # (s since start, KiB)

    def sample(self, t: float) -> None:
        rss = self.proc.rss_kb()
        if rss is not None:
            self.samples.append((t, rss))

    def growth(self, warmup: float) -> dict:
        after = [(t, r) for t, r in self.samples if t >= warmup]
        if len(after) < 2:
            return {"at_warmup_kib": None, "last_kib": None, "growth_kib": math.nan,
                    "max_excursion_kib": math.nan, "slope_kib_per_h": math.nan}
        base = after[0][1]
        return {"first_kib": self.samples[0][1], "at_warmup_kib": base, "last_kib": after[-1][1],
                "growth_kib": after[-1][1] - base, "max_excursion_kib": max(r for _, r in after) - base,
                "slope_kib_per_h": slope([t for t, _ in after], [float(r) for _, r in after]) * 3600.0}


def soak(rclpy_node, ns: str, a, twin: Node, monitor: Node) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from ema_msgs.msg import MonitorFlags
    from sensor_msgs.msg import JointState
    period_ns = round(1e9 / a.rate)
    joints = RawReader(rclpy_node, JointState, f"{ns}/joint_states", qos(DEPTH))
    flags = RawReader(rclpy_node, MonitorFlags, f"{ns}/ema_monitor/monitor_flags", qos(DEPTH))
    diags = Reader(rclpy_node, DiagnosticArray, f"{ns}/diagnostics", qos(100))
    streams = {"joint_states": Stream(period_ns), "monitor_flags": Stream(period_ns)}
    readers = {"joint_states": joints, "monitor_flags": flags}
    # Both streams flowing before the window opens (discovery).
    deadline = time.monotonic() + 30.0
    seen = set()
    while len(seen) < 2:
        for name, r in readers.items():
            if r.take() is not None:
                seen.add(name)
        if time.monotonic() > deadline:
            raise SystemExit(f"no traffic on {sorted(set(readers) - seen)} within 30 s")
        joints.wait(0.05)
    rss = {"twin": RssTrack(twin), "monitor": RssTrack(monitor)}
    cpu0 = {"twin": twin.cpu_s(), "monitor": monitor.cpu_s()}
    last_twin: dict[str, str] | None = None
    start = time.monotonic()
    end = start + a.duration
    next_rss = start
    next_row = start + a.interval
    smaps_warm: dict[str, dict[str, int]] = {}
    print(f"{'t [s]':>7} {'twin RSS':>9} {'mon RSS':>9} {'joints %':>9} {'flags %':>9} {'late':>6} "
          f"{'dropped':>7}", file=sys.stderr, flush=True)
    interrupted = False
    try:
        while (now := time.monotonic()) < end:
            got = False
            for name, reader in readers.items():
                while (stamp := reader.stamp_ns()) is not None:
                    streams[name].add(stamp)
                    got = True
            while (d := diags.take()) is not None:
                last_twin = twin_values(d) or last_twin
            if now >= next_rss:
                for track in rss.values():
                    track.sample(now - start)
                if a.smaps and not smaps_warm and now - start >= a.warmup:
                    smaps_warm = {"twin": smaps(twin.pid), "monitor": smaps(monitor.pid)}
                next_rss += a.rss_interval
            if now >= next_row:
                row(now - start, rss, streams, last_twin)
                next_row += a.interval
            if twin.popen.poll() is not None or monitor.popen.poll() is not None:
                raise SystemExit(f"a node exited during the soak; logs: {twin.log}, {monitor.log}")
            if not got:
                joints.wait(0.01)
    except KeyboardInterrupt:  # Ctrl-C ends the window early; what was measured is reported
        interrupted = True
        print("soak: interrupted, reporting the window so far", file=sys.stderr, flush=True)
    elapsed = time.monotonic() - start
    for track in rss.values():
        track.sample(elapsed)
    row(elapsed, rss, streams, last_twin)
    result = {"duration_s": round(elapsed, 1), "publish_rate_hz": a.rate, "warmup_s": a.warmup,
              "interrupted": interrupted}
    for name, s in streams.items():
        result[name] = s.summary()
    for name, proc in (("twin", twin), ("monitor", monitor)):
        result[f"{name}_rss"] = rss[name].growth(a.warmup)
        result[f"{name}_cpu_percent"] = round(100.0 * ((proc.cpu_s() or 0.0) - (cpu0[name] or 0.0)) / elapsed, 1)
        if smaps_warm:
            result[f"{name}_smaps_growth_kib"] = smaps_growth(smaps_warm[name], smaps(proc.pid))
    if last_twin:
        result["twin_counters"] = {k: last_twin.get(k) for k in
                                   ("snapshots_sent", "snapshots_dropped", "late_publishes", "max_lateness [ms]")}
    for r in (joints, flags, diags):
        rclpy_node.destroy_subscription(r.sub)
    return result


def row(t: float, rss: dict, streams: dict, last_twin: dict | None) -> None:
    def kib(track):
        return f"{track.samples[-1][1]:>9}" if track.samples else f"{'-':>9}"
    late = last_twin.get("late_publishes", "-") if last_twin else "-"
    dropped = last_twin.get("snapshots_dropped", "-") if last_twin else "-"
    print(f"{t:>7.0f} {kib(rss['twin'])} {kib(rss['monitor'])} "
          f"{streams['joint_states'].delivery_percent:>9.4f} {streams['monitor_flags'].delivery_percent:>9.4f} "
          f"{late:>6} {dropped:>7}", file=sys.stderr, flush=True)


def verdict(r: dict) -> list[str]:
    """The targets that failed."""
    failed = []
    if r.get("interrupted"):
        failed.append(f"interrupted after {r['duration_s']:.0f} s")
    for name in ("joint_states", "monitor_flags"):
        if not r[name]["delivery_percent"] >= DELIVERY_TARGET:
            failed.append(f"{name} delivery {r[name]['delivery_percent']:.4f} % < {DELIVERY_TARGET} %")
    for name in ("twin", "monitor"):
        g = r[f"{name}_rss"]["growth_kib"]
        if not g < RSS_GROWTH_TARGET_KIB:
            failed.append(f"{name} RSS growth {g} KiB >= {RSS_GROWTH_TARGET_KIB:.0f} KiB")
    return failed


def print_table(r: dict) -> None:
    print(f"soak: {r['duration_s']:.0f} s at {r['publish_rate_hz']:g} Hz, load average "
          f"{' '.join(f'{x:.2f}' for x in r['loadavg'])} -> {' '.join(f'{x:.2f}' for x in r['loadavg_end'])} "
          f"({r['cpus']} CPUs)")
    print(f"command: {r['command']}")
    for name in ("joint_states", "monitor_flags"):
        s = r[name]
        print(f"{name:<14} delivery {s['delivery_percent']:.4f} % ({s['received']}/{s['expected']}, "
              f"{s['missing']} missing in {s['gaps']} gaps, {s['out_of_order']} out of order)   "
              f"target >= {DELIVERY_TARGET} %")
    for name in ("twin", "monitor"):
        g = r[f"{name}_rss"]
        print(f"{name:<14} VmRSS {g.get('first_kib')} KiB at start, {g['at_warmup_kib']} KiB at {r['warmup_s']:g} s, "
              f"{g['last_kib']} KiB at the end: growth {g['growth_kib']} KiB (max excursion "
              f"{g['max_excursion_kib']} KiB, slope {g['slope_kib_per_h']:.1f} KiB/h)   "
              f"target < {RSS_GROWTH_TARGET_KIB:.0f} KiB; CPU {r[f'{name}_cpu_percent']} % of a core")
        for mapping, kib in r.get(f"{name}_smaps_growth_kib", []):
            print(f"    smaps {kib:+8d} KiB  {mapping}")
    if "twin_counters" in r:
        c = r["twin_counters"]
        print(f"twin counters  late_publishes {c['late_publishes']}, snapshots_dropped {c['snapshots_dropped']}, "
              f"snapshots_sent {c['snapshots_sent']}, max_lateness {c['max_lateness [ms]']} ms")
    failed = verdict(r)
    print("verdict: " + ("all targets met" if not failed else "FAILED: " + "; ".join(failed)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=3600.0, help="soak window [s], default 3600")
    ap.add_argument("--warmup", type=float, default=60.0, help="RSS growth counted after this [s], default 60")
    ap.add_argument("--rate", type=float, default=1000.0, help="node.publish_rate of the twin [Hz], default 1000")
    ap.add_argument("--interval", type=float, default=60.0, help="progress row period [s], default 60")
    ap.add_argument("--rss-interval", type=float, default=1.0, help="RSS sample period [s], default 1")
    ap.add_argument("--smaps", action="store_true", help="list the mappings whose RSS grew after the warm-up")
    ap.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: a free one in 1..101)")
    ap.add_argument("--bin-dir", type=Path, default=RELEASE, help="where the release binaries are")
    ap.add_argument("--log-dir", type=Path, default=Path("/tmp"), help="node logs go here")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    a = ap.parse_args()
    if not (a.duration > a.warmup >= 0 and a.rate > 0 and a.interval > 0 and a.rss_interval > 0):
        ap.error("need duration > warmup >= 0 and rate, interval, rss-interval > 0")
    for b in ("ema_twin", "ema_monitor"):
        if not os.access(a.bin_dir / b, os.X_OK):
            ap.error(f"{a.bin_dir / b} missing: cargo build --release -p {b}")
    domain, _lock, env, context, node = ros_session(a.domain, f"soak_ros_{os.getpid()}")
    import rclpy
    report: dict = {"domain": domain, "loadavg": list(os.getloadavg()), "cpus": os.cpu_count(),
                    "command": " ".join([Path(sys.executable).name] + sys.argv)}
    started: list[Node] = []
    tag = os.getpid()
    ns = "/soak"
    try:
        twin = Node([str(a.bin_dir / "ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}",
                     "-p", f"node.publish_rate:={a.rate}"],
                    env, r"ema_twin: ready", a.log_dir / f"soak_twin_{tag}.log")
        started.append(twin)
        monitor = Node([str(a.bin_dir / "ema_monitor"), "--ros-args", "-r", f"__ns:={ns}"], env,
                       r"ema_monitor: ready", a.log_dir / f"soak_monitor_{tag}.log")
        started.append(monitor)
        print(f"soak: twin at {a.rate:g} Hz + monitor for {a.duration:g} s on domain {domain}; "
              f"logs {twin.log}, {monitor.log}", file=sys.stderr, flush=True)
        report.update(soak(node, ns, a, twin, monitor))
        report["loadavg_end"] = list(os.getloadavg())
    finally:
        for p in reversed(started):
            p.stop()
        node.destroy_node()
        rclpy.shutdown(context=context)
    if a.json:
        print(json.dumps(report, indent=1, default=str))
    else:
        print_table(report)
    return 1 if verdict(report) else 0


if __name__ == "__main__":
    sys.exit(main())
