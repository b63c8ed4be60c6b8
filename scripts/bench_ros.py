#!/usr/bin/env python3
"""Benchmark of the EMA node suite over real ROS 2 (rclpy), not a test.

Run with the venv's python after `cargo build --release -p ema_twin -p ema_monitor`::

    .venv/bin/python scripts/bench_ros.py                 # 60 s at 1 kHz + 10 s fast mode
    .venv/bin/python scripts/bench_ros.py --duration 20 --json
    .venv/bin/python scripts/bench_ros.py --soak --duration 3600

What it measures (each twin is the release binary, started and stopped here,
in its own namespace on one ROS_DOMAIN_ID):

1. ``realtime`` twin at ``node.publish_rate`` 1 kHz, for ``--duration`` s:
   * ``/joint_states`` delivery: the twin stamps sample ``n`` at exactly
     ``t0 + n / rate``, so the received stamps give the sequence; delivery =
     received / expected over the stamp span, gaps = missing stamps;
   * inter-arrival jitter: receive-time intervals minus the nominal period
     (p50 / p99 / max of ``|interval - period|``). The receiver is this
     Python process on a shared machine, so this bounds the jitter from
     above (the client's own scheduling is included);
   * one-way latency: receive wall time - header stamp (realtime stamps are
     wall-clock times) p50 / p99 / max;
   * the twin's lateness against real time, from its ``<node>: twin``
     diagnostics (``lag [ms]``, ``max_lateness [ms]``, ``late_publishes``,
     ``snapshots_dropped``), and the slope of the lag over the run (growing
     lateness would show as a positive slope);
   * CPU time and resident memory (``/proc/<pid>``) of the twin, and of the
     monitor with ``--with-monitor`` (started on the same topics).
2. ``fast`` twin (``-p node.time_mode:=fast -p node.publish_rate:=100``:
   every topic at 100 Hz of twin time) for ``--fast-duration`` s: the
   real-time factor = advance of ``/clock`` / wall time.
3. ``--soak``: the realtime twin only, for ``--duration`` s, with a row every
   ``--soak-interval`` s: VmRSS (``/proc/<pid>/status``), the lag and the
   late / dropped counters over time, and the delivery so far.

Prints a table, or with ``--json`` one JSON object.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RELEASE = ROOT / "target" / "release"


# --------------------------------------------------------------------------- processes

def claim_domain() -> tuple[int, object]:
    """A free ROS_DOMAIN_ID in 1..101, claimed by flock (as the tests do)."""
    start = os.getpid() % 101
    for i in range(101):
        domain = 1 + (start + i) % 101
        handle = open(f"/tmp/ema_test_domain_{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return domain, handle
        except OSError:
            handle.close()
    raise SystemExit("no free ROS domain in 1..101; give --domain")


class Node:
    """A suite binary in its own process group; stopped by SIGINT."""

    def __init__(self, argv: list[str], env: dict[str, str], ready: str, log: Path):
        self.log = log
        self.out = open(log, "wb")
        self.popen = subprocess.Popen(argv, stdout=self.out, stderr=subprocess.STDOUT, env=env,
                                      stdin=subprocess.DEVNULL, start_new_session=True)
        deadline = time.monotonic() + 20.0
        while not re.search(ready, log.read_text(errors="replace")):
            if self.popen.poll() is not None:
                raise SystemExit(f"{argv[0]} exited with {self.popen.returncode}:\n{log.read_text()[-2000:]}")
            if time.monotonic() > deadline:
                self.stop()
                raise SystemExit(f"{argv[0]} not ready within 20 s")
            time.sleep(0.02)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def rss_kb(self) -> int | None:
        try:
            for line in open(f"/proc/{self.pid}/status"):
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        except OSError:
            return None
        return None

    def cpu_s(self) -> float | None:
        try:
            fields = open(f"/proc/{self.pid}/stat").read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except OSError:
            return None

    def stop(self) -> int:
        for sig, grace in ((signal.SIGINT, 3.0), (signal.SIGKILL, 3.0)):
            if self.popen.poll() is not None:
                break
            try:
                os.killpg(self.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.popen.wait(grace)
            except subprocess.TimeoutExpired:
                pass
        self.out.close()
        return self.popen.wait()


# --------------------------------------------------------------------------- rclpy reading

class Reader:
    """A subscription read with a wait set and ``take`` (no executor: ~40 us a message)."""

    def __init__(self, node, msg_type, topic: str, qos):
        from rclpy.impl.implementation_singleton import rclpy_implementation as impl
        self.sub = node.create_subscription(msg_type, topic, lambda _m: None, qos)
        self.wait_set = impl.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)

    def take(self):
        with self.sub.handle:
            taken = self.sub.handle.take_message(self.sub.msg_type, self.sub.raw)
        return None if taken is None else taken[0]

    def wait(self, timeout: float) -> None:
        self.wait_set.clear_entities()
        self.wait_set.add_subscription(self.sub.handle)
        self.wait_set.wait(int(max(timeout, 0.0) * 1e9))


def qos(depth: int, best_effort: bool = False):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def ns_of(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def pct(values: list[float], p: float) -> float:
    if not values:
        return math.nan
    s = sorted(values)
    return s[min(len(s) - 1, int(p / 100.0 * len(s)))]


def slope(xs: list[float], ys: list[float]) -> float:
    if len(xs) < 2:
        return math.nan
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return math.nan if sxx == 0 else sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def twin_values(array) -> dict[str, str] | None:
    for s in array.status:
        if s.name.endswith(": twin"):
            return {kv.key: kv.value for kv in s.values}
    return None


# --------------------------------------------------------------------------- phases

def realtime_phase(rclpy_node, ns: str, duration: float, rate: float, twin: Node,
                   monitor: Node | None, soak_interval: float | None) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    joints = Reader(rclpy_node, JointState, f"{ns}/joint_states", qos(1000))
    diags = Reader(rclpy_node, DiagnosticArray, f"{ns}/diagnostics", qos(100))
    period_ns = round(1e9 / rate)
    stamps: list[int] = []
    rx: list[int] = []
    lag: list[tuple[float, float]] = []  # (wall s since start, lag ms)
    last_twin: dict[str, str] | None = None
    soak_rows: list[dict] = []
    # First sample (discovery), then the measured window.
    deadline = time.monotonic() + 20.0
    while joints.take() is None:
        if time.monotonic() > deadline:
            raise SystemExit(f"no {ns}/joint_states within 20 s")
        joints.wait(0.1)
    cpu0 = {"twin": twin.cpu_s(), "monitor": monitor.cpu_s() if monitor else None}
    start = time.monotonic()
    end = start + duration
    next_row = start + (soak_interval or math.inf)
    rss: dict[str, list[int]] = {"twin": [], "monitor": []}
    next_rss = start
    while (now := time.monotonic()) < end:
        got = False
        while (m := joints.take()) is not None:
            rx.append(time.time_ns())
            stamps.append(ns_of(m.header.stamp))
            got = True
        while (a := diags.take()) is not None:
            v = twin_values(a)
            if v is not None:
                last_twin = v
                lag.append((time.monotonic() - start, float(v["lag [ms]"])))
        if now >= next_rss:
            rss["twin"].append(twin.rss_kb() or 0)
            if monitor:
                rss["monitor"].append(monitor.rss_kb() or 0)
            next_rss = now + 1.0
        if now >= next_row:
            soak_rows.append(soak_row(now - start, stamps, period_ns, twin, last_twin, lag))
            next_row = now + soak_interval
        if not got:
            joints.wait(0.01)
    elapsed = time.monotonic() - start
    cpu = {"twin": twin.cpu_s(), "monitor": monitor.cpu_s() if monitor else None}
    result = {"duration_s": round(elapsed, 3), "publish_rate_hz": rate}
    result.update(delivery(stamps, period_ns))
    intervals = [(b - a) * 1e-6 for a, b in zip(rx, rx[1:])]
    jitter = [abs(i - period_ns * 1e-6) for i in intervals]
    latency = [(r - s) * 1e-6 for r, s in zip(rx, stamps)]
    result["arrival_jitter_ms"] = {"p50": pct(jitter, 50), "p99": pct(jitter, 99), "max": max(jitter, default=math.nan)}
    result["latency_ms"] = {"p50": pct(latency, 50), "p99": pct(latency, 99), "max": max(latency, default=math.nan)}
    lags = [l for _, l in lag]
    result["twin_lag_ms"] = {"p50": pct(lags, 50), "p99": pct(lags, 99), "max": max(lags, default=math.nan),
                             "slope_ms_per_min": slope([t for t, _ in lag], lags) * 60.0, "samples": len(lags)}
    if last_twin:
        result["twin_counters"] = {k: last_twin[k] for k in
                                   ("snapshots_sent", "snapshots_dropped", "late_publishes", "max_lateness [ms]")}
    for name, proc in (("twin", twin), ("monitor", monitor)):
        if proc is None:
            continue
        used = (cpu[name] or 0.0) - (cpu0[name] or 0.0)
        result[f"{name}_cpu_percent"] = round(100.0 * used / elapsed, 1)
        result[f"{name}_rss_kb"] = {"first": rss[name][0], "last": rss[name][-1], "max": max(rss[name])}
    if soak_interval:
        soak_rows.append(soak_row(elapsed, stamps, period_ns, twin, last_twin, lag))
        result["soak"] = soak_rows
    rclpy_node.destroy_subscription(joints.sub)
    rclpy_node.destroy_subscription(diags.sub)
    return result


def delivery(stamps: list[int], period_ns: int) -> dict:
    if len(stamps) < 2:
        return {"received": len(stamps), "expected": None, "delivery_percent": math.nan, "gaps": None}
    unique = sorted(set(stamps))
    expected = round((unique[-1] - unique[0]) / period_ns) + 1
    steps = [round((b - a) / period_ns) for a, b in zip(unique, unique[1:])]
    return {"received": len(unique), "expected": expected,
            "delivery_percent": 100.0 * len(unique) / expected,
            "gaps": sum(1 for s in steps if s > 1), "missing": sum(s - 1 for s in steps if s > 1),
            "out_of_order": sum(1 for a, b in zip(stamps, stamps[1:]) if b <= a),
            "stamp_period_ms_median": statistics.median(steps) * period_ns * 1e-6}


def soak_row(t: float, stamps: list[int], period_ns: int, twin: Node, last: dict | None, lag) -> dict:
    d = delivery(stamps, period_ns)
    recent = [l for tt, l in lag if tt > t - 60.0]
    return {"t_s": round(t, 1), "rss_kb": twin.rss_kb(), "delivery_percent": d["delivery_percent"],
            "lag_ms_p99_last_min": pct(recent, 99),
            "late_publishes": last.get("late_publishes") if last else None,
            "snapshots_dropped": last.get("snapshots_dropped") if last else None}


def fast_phase(rclpy_node, duration: float) -> dict:
    from rosgraph_msgs.msg import Clock
    clock = Reader(rclpy_node, Clock, "/clock", qos(100, best_effort=True))
    deadline = time.monotonic() + 20.0
    while (first := clock.take()) is None:
        if time.monotonic() > deadline:
            raise SystemExit("no /clock within 20 s")
        clock.wait(0.1)
    samples = [(time.monotonic(), ns_of(first.clock))]
    end = time.monotonic() + duration
    received = 1
    while time.monotonic() < end:
        m = None
        while (x := clock.take()) is not None:
            m = x
            received += 1
        if m is not None:
            samples.append((time.monotonic(), ns_of(m.clock)))
        else:
            clock.wait(0.01)
    rclpy_node.destroy_subscription(clock.sub)
    (w0, c0), (w1, c1) = samples[0], samples[-1]
    wall = w1 - w0
    return {"wall_s": round(wall, 3), "sim_s": round((c1 - c0) * 1e-9, 3),
            "real_time_factor": (c1 - c0) * 1e-9 / wall if wall > 0 else math.nan,
            "clock_msgs_received": received}


# --------------------------------------------------------------------------- report

def fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.{digits}f}"
    return str(v)


def print_table(r: dict) -> None:
    rt = r["realtime"]
    rows = [("machine load (1/5/15 min)", " ".join(fmt(x, 2) for x in r["loadavg"]), "")]
    rows += [
        (f"/joint_states delivery over {rt['duration_s']:.0f} s", f"{fmt(rt['delivery_percent'], 3)} %"
         f" ({rt['received']}/{rt['expected']}, {rt['gaps']} gaps)", ">= 99.9 %"),
        ("stamp period (median)", f"{fmt(rt.get('stamp_period_ms_median'))} ms", "1.000 ms"),
        ("arrival jitter |dt - T| p50 / p99 / max", " / ".join(fmt(rt["arrival_jitter_ms"][k]) for k in
                                                             ("p50", "p99", "max")) + " ms", ""),
        ("latency rx - stamp p50 / p99 / max", " / ".join(fmt(rt["latency_ms"][k]) for k in ("p50", "p99", "max"))
         + " ms", "p99 < 2 ms"),
        ("twin lag p50 / p99 / max", " / ".join(fmt(rt["twin_lag_ms"][k]) for k in ("p50", "p99", "max")) + " ms",
         ""),
        ("twin lag trend", f"{fmt(rt['twin_lag_ms']['slope_ms_per_min'], 4)} ms/min", "no growth (~0)"),
    ]
    if "twin_counters" in rt:
        c = rt["twin_counters"]
        rows.append(("twin late / dropped / sent", f"{c['late_publishes']} / {c['snapshots_dropped']} / "
                     f"{c['snapshots_sent']}", ""))
    for name in ("twin", "monitor"):
        if f"{name}_cpu_percent" in rt:
            m = rt[f"{name}_rss_kb"]
            rows.append((f"{name} CPU / RSS first..max", f"{rt[f'{name}_cpu_percent']} % of a core / "
                         f"{m['first'] / 1024:.1f}..{m['max'] / 1024:.1f} MiB", ""))
    if "fast" in r:
        f = r["fast"]
        rows.append((f"fast mode RTF (100 Hz topics, {f['wall_s']:.0f} s)", f"{fmt(f['real_time_factor'], 1)} x "
                     f"({f['sim_s']:.1f} s of twin time)", ">= 50 x"))
    width = max(len(a) for a, _, _ in rows)
    vwidth = max(len(b) for _, b, _ in rows)
    print(f"{'quantity':<{width}}  {'measured':<{vwidth}}  target")
    for a, b, c in rows:
        print(f"{a:<{width}}  {b:<{vwidth}}  {c}")
    if "soak" in rt:
        print("\nsoak: t [s], VmRSS [KiB], delivery [%], lag p99 last min [ms], late, dropped")
        for row in rt["soak"]:
            print(f"{row['t_s']:>8}  {fmt(row['rss_kb']):>8}  {fmt(row['delivery_percent'], 3):>8}  "
                  f"{fmt(row['lag_ms_p99_last_min']):>7}  {fmt(row['late_publishes']):>6}  "
                  f"{fmt(row['snapshots_dropped']):>6}")


# --------------------------------------------------------------------------- main

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=60.0, help="realtime (or soak) window [s], default 60")
    ap.add_argument("--fast-duration", type=float, default=10.0, help="fast-mode window [s], default 10")
    ap.add_argument("--rate", type=float, default=1000.0, help="node.publish_rate of the realtime twin [Hz]")
    ap.add_argument("--soak", action="store_true", help="soak: realtime twin only, a row every --soak-interval s")
    ap.add_argument("--soak-interval", type=float, default=60.0, help="soak row period [s], default 60")
    ap.add_argument("--with-monitor", action="store_true", help="also run ema_monitor on the realtime twin")
    ap.add_argument("--no-fast", action="store_true", help="skip the fast-mode phase")
    ap.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: a free one in 1..101)")
    ap.add_argument("--bin-dir", type=Path, default=RELEASE, help="where the release binaries are")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--log-dir", type=Path, default=Path("/tmp"), help="node logs go here")
    a = ap.parse_args()
    if not (a.duration > 0 and a.fast_duration > 0 and a.rate > 0 and a.soak_interval > 0):
        ap.error("durations, rate and interval must be > 0")
    for b in ("ema_twin",) + (("ema_monitor",) if a.with_monitor else ()):
        if not os.access(a.bin_dir / b, os.X_OK):
            ap.error(f"{a.bin_dir / b} missing: cargo build --release -p {b}")
    if a.domain is None:
        domain, _lock = claim_domain()
    else:
        domain, _lock = a.domain, None
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RMW_IMPLEMENTATION="rmw_fastrtps_cpp", ROS_DISTRO="jazzy")
    os.environ.update(env)

    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(f"bench_ros_{os.getpid()}", context=context)
    report: dict = {"domain": domain, "loadavg": list(os.getloadavg()), "cpus": os.cpu_count(),
                    "command": " ".join([Path(sys.executable).name] + sys.argv)}
    started: list[Node] = []
    tag = os.getpid()
    try:
        ns = "/bench_rt"
        twin = Node([str(a.bin_dir / "ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}",
                     "-p", f"node.publish_rate:={a.rate}", "-p", "node.diagnostics_period:=0.5"],
                    env, r"ema_twin: ready", a.log_dir / f"bench_twin_rt_{tag}.log")
        started.append(twin)
        monitor = None
        if a.with_monitor:
            monitor = Node([str(a.bin_dir / "ema_monitor"), "--ros-args", "-r", f"__ns:={ns}"], env,
                           r"ema_monitor: ready", a.log_dir / f"bench_monitor_{tag}.log")
            started.append(monitor)
        if not a.json:
            print(f"realtime twin at {a.rate:g} Hz for {a.duration:g} s on domain {domain} ...", file=sys.stderr)
        report["realtime"] = realtime_phase(node, ns, a.duration, a.rate, twin, monitor,
                                            a.soak_interval if a.soak else None)
        for p in reversed(started):
            p.stop()
        started.clear()
        if not a.soak and not a.no_fast:
            if not a.json:
                print(f"fast twin, 100 Hz topics, for {a.fast_duration:g} s ...", file=sys.stderr)
            fast = Node([str(a.bin_dir / "ema_twin"), "run", "--ros-args", "-r", "__ns:=/bench_fast",
                         "-p", "node.time_mode:=fast", "-p", "node.publish_rate:=100"],
                        env, r"ema_twin: ready", a.log_dir / f"bench_twin_fast_{tag}.log")
            started.append(fast)
            report["fast"] = fast_phase(node, a.fast_duration)
            report["fast"]["twin_cpu_s"] = fast.cpu_s()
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
