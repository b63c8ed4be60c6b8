#!/usr/bin/env python3
"""Benchmark of the EMA node suite over real ROS 2 (rclpy), not a test.

Run with the venv's python after `cargo build --release -p ema_twin -p ema_monitor`::

    .venv/bin/python scripts/bench_ros.py                  # idle + loaded, 3 x 30 s each, fast mode
    .venv/bin/python scripts/bench_ros.py --load idle --runs 1 --duration 10 --json
    .venv/bin/python scripts/bench_ros.py --compare-sched 80   # also with SCHED_FIFO 80 (needs the privilege)
    .venv/bin/python scripts/bench_ros.py --soak --duration 3600

What it measures (each twin is the release binary, started and stopped here
for every run, in its own namespace on one ROS_DOMAIN_ID; the figures of
``--runs`` runs are printed as min / median / max):

1. the live stream: a ``realtime`` twin at ``node.publish_rate`` 1 kHz for
   ``--duration`` s, read by an independent rclpy subscriber to
   ``/joint_states`` (reliable, keep-last 1000), on an idle machine and with
   two busy loops loading the cores (``--load idle|loaded|both``; the
   busy loops are started and stopped here):
   * delivery: the twin stamps sample ``n`` at exactly ``t0 + n / rate``, so
     the received stamps give the sequence; delivery = received / expected
     over the stamp span, gaps = missing stamps;
   * end-to-end latency = DDS receive timestamp (rmw message info) − header
     stamp (realtime stamps are wall-clock times) p50 / p99 / max;
   * lateness = DDS source timestamp (the writer's, set when the twin hands
     the sample to DDS) − header stamp, p50 / p99 / max: how late the twin
     published each sample;
   * the Python-side latency (``time.time_ns()`` at ``take`` − stamp), which
     adds this receiver's own scheduling;
   * the twin's own view from its ``<node>: twin`` diagnostics
     (``lateness_p99_total [ms]``, ``late_publishes``, ``snapshots_dropped``)
     and the trend of ``lag [ms]``; CPU and RSS of the twin (``/proc``), and
     of the monitor with ``--with-monitor``.
   ``--sched-priority N`` runs the twin with ``-p node.sched_priority:=N``;
   ``--compare-sched N`` runs every condition without and with it.
2. fast mode: a ``fast`` twin with its topics at ``--fast-rates`` (default
   100 and 1000 Hz of twin time) for ``--fast-duration`` s each: the
   real-time factor = advance of ``/clock`` / wall time, read by a
   best-effort keep-last-1 subscriber that drains every 50 ms (like a
   sim-time node); beside it the model alone (``ema_twin bench``, the 10 s
   Table 2 hold), unless ``--no-model-bench``.
3. ``--soak``: the realtime twin only, for ``--duration`` s, with a row every
   ``--soak-interval`` s: VmRSS (``/proc/<pid>/status``), the lag and the
   late / dropped counters over time, and the delivery so far.

Prints a table, or with ``--json`` one JSON object, with the machine's load
average before and after, the CPU count, the date and the command.
"""

from __future__ import annotations

import argparse
import contextlib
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
        """The next message, or None."""
        taken = self.take_with_info()
        return None if taken is None else taken[0]

    def take_with_info(self):
        """The next ``(message, info)`` (info: rmw ``source_timestamp`` and
        ``received_timestamp`` [ns]), or None."""
        with self.sub.handle:
            return self.sub.handle.take_message(self.sub.msg_type, self.sub.raw)

    def wait(self, timeout: float) -> None:
        self.wait_set.clear_entities()
        self.wait_set.add_subscription(self.sub.handle)
        self.wait_set.wait(int(max(timeout, 0.0) * 1e9))


def ros_session(domain_arg: int | None, node_name: str):
    """The rclpy side of a script: claims ``domain_arg`` or a free ROS_DOMAIN_ID,
    points this process's environment at it (Fast DDS, Jazzy) and opens an rclpy
    context (no signal handlers: Ctrl-C stays a KeyboardInterrupt) and a node
    ``node_name`` there. Returns ``(domain, lock, env, context, node)``; keep
    ``lock`` alive while the domain is in use."""
    domain, lock = (domain_arg, None) if domain_arg is not None else claim_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RMW_IMPLEMENTATION="rmw_fastrtps_cpp", ROS_DISTRO="jazzy")
    os.environ.update(env)
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    return domain, lock, env, context, rclpy.create_node(node_name, context=context)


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


def spread(values: list[float]) -> dict:
    return {"p50": pct(values, 50), "p99": pct(values, 99), "max": max(values, default=math.nan)}


def twin_level(array) -> int | None:
    for s in array.status:
        if s.name.endswith(": twin"):
            return s.level[0] if isinstance(s.level, bytes) else int(s.level)
    return None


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
    source: list[int] = []
    received: list[int] = []
    lag: list[tuple[float, float]] = []  # (wall s since start, lag ms)
    last_twin: dict[str, str] | None = None
    diag_levels: dict[int, int] = {}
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
        while (taken := joints.take_with_info()) is not None:
            m, info = taken
            rx.append(time.time_ns())
            stamps.append(ns_of(m.header.stamp))
            source.append(info["source_timestamp"])
            received.append(info["received_timestamp"])
            got = True
        while (a := diags.take()) is not None:
            v = twin_values(a)
            lvl = twin_level(a)
            if lvl is not None:
                diag_levels[lvl] = diag_levels.get(lvl, 0) + 1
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
    result["arrival_jitter_ms"] = spread(jitter)
    result["e2e_ms"] = spread([(r - s) * 1e-6 for r, s in zip(received, stamps)])
    result["lateness_ms"] = spread([(r - s) * 1e-6 for r, s in zip(source, stamps)])
    result["python_latency_ms"] = spread([(r - s) * 1e-6 for r, s in zip(rx, stamps)])
    lags = [l for _, l in lag]
    result["twin_lag_ms"] = {"p50": pct(lags, 50), "p99": pct(lags, 99), "max": max(lags, default=math.nan),
                             "slope_ms_per_min": slope([t for t, _ in lag], lags) * 60.0, "samples": len(lags)}
    if last_twin:
        result["twin_counters"] = {k: last_twin.get(k) for k in
                                   ("snapshots_sent", "snapshots_dropped", "late_publishes", "max_lateness [ms]",
                                    "lateness_p99_total [ms]")}
        result["twin_diag_levels"] = diag_levels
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
    clock = Reader(rclpy_node, Clock, "/clock", qos(1, best_effort=True))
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
        time.sleep(0.05)
    rclpy_node.destroy_subscription(clock.sub)
    (w0, c0), (w1, c1) = samples[0], samples[-1]
    wall = w1 - w0
    return {"wall_s": round(wall, 3), "sim_s": round((c1 - c0) * 1e-9, 3),
            "real_time_factor": (c1 - c0) * 1e-9 / wall if wall > 0 else math.nan,
            "clock_msgs_received": received}


# --------------------------------------------------------------------------- load

class BusyLoops:
    """``n`` busy loops (one Python process each, normal priority), the
    "loaded machine" condition; stopped on exit."""

    def __init__(self, n: int):
        self.procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True,
                                       stdin=subprocess.DEVNULL) for _ in range(n)]
        time.sleep(0.5)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
            p.wait()


# --------------------------------------------------------------------------- report

LIVE_METRICS = [  # (label, getter, unit, target)
    ("delivery", lambda r: r["delivery_percent"], "%", ">= 99.9"),
    ("e2e p50", lambda r: r["e2e_ms"]["p50"], "ms", ""),
    ("e2e p99", lambda r: r["e2e_ms"]["p99"], "ms", "<= 2"),
    ("e2e max", lambda r: r["e2e_ms"]["max"], "ms", ""),
    ("lateness p50", lambda r: r["lateness_ms"]["p50"], "ms", ""),
    ("lateness p99", lambda r: r["lateness_ms"]["p99"], "ms", "<= 1"),
    ("lateness max", lambda r: r["lateness_ms"]["max"], "ms", ""),
    ("python rx - stamp p99", lambda r: r["python_latency_ms"]["p99"], "ms", ""),
    ("twin diag lateness p99", lambda r: num(r.get("twin_counters", {}).get("lateness_p99_total [ms]")), "ms", ""),
    ("twin dropped", lambda r: num(r.get("twin_counters", {}).get("snapshots_dropped")), "", "0"),
    ("twin CPU", lambda r: r.get("twin_cpu_percent", math.nan), "% core", ""),
]


def num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def mmm(values: list[float]) -> list[float]:
    v = [x for x in values if not math.isnan(x)]
    return [min(v), statistics.median(v), max(v)] if v else [math.nan] * 3


def fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.{digits}f}"
    return str(v)


def summarise(runs: list[dict], metrics) -> dict:
    return {label: mmm([get(r) for r in runs]) for label, get, _, _ in metrics}


def print_table(r: dict) -> None:
    print(f"{r['date']}  {r['cpus']} CPUs  {r['cpu_model']}")
    print(f"load average (1/5/15 min) before {' '.join(fmt(x, 2) for x in r['loadavg'])}, "
          f"after {' '.join(fmt(x, 2) for x in r.get('loadavg_end', []))}")
    print(f"command: {r['command']}")
    for block in r.get("live", []):
        sched = f"SCHED_FIFO {block['sched_priority']}" if block["sched_priority"] else "normal scheduling"
        n = len(block["runs"])
        print(f"\nlive stream, {block['condition']}, {sched}: {n} x {block['duration_s']:g} s at "
              f"{block['rate_hz']:g} Hz (min / median / max over runs)")
        rows = [(f"{label} [{unit}]" if unit else label,
                 " / ".join(fmt(x) for x in block["summary"][label]), target)
                for label, _, unit, target in LIVE_METRICS]
        width = max(len(a) for a, _, _ in rows)
        vwidth = max(len(b) for _, b, _ in rows)
        for a, b, c in rows:
            print(f"  {a:<{width}}  {b:<{vwidth}}  {c}")
        levels = [run.get("twin_diag_levels", {}) for run in block["runs"]]
        print(f"  twin diagnostics levels seen (0 OK, 1 WARN, 2 ERROR) per run: {levels}")
    if r.get("fast"):
        print("\nfast mode real-time factor (min / median / max over runs):")
        for f in r["fast"]:
            print(f"  topics at {f['rate_hz']:g} Hz: {' / '.join(fmt(x, 1) for x in f['rtf'])} x "
                  f"({len(f['runs'])} x {f['duration_s']:g} s)  target >= {f['target']} x")
        if r.get("model_bench"):
            print(f"  model alone (ema_twin bench, 10 s Table 2 hold): {r['model_bench']}")
    if "soak" in r:
        print("\nsoak: t [s], VmRSS [KiB], delivery [%], lag p99 last min [ms], late, dropped")
        for row in r["soak"]:
            print(f"{row['t_s']:>8}  {fmt(row['rss_kb']):>8}  {fmt(row['delivery_percent'], 3):>8}  "
                  f"{fmt(row['lag_ms_p99_last_min']):>7}  {fmt(row['late_publishes']):>6}  "
                  f"{fmt(row['snapshots_dropped']):>6}")


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "?"


def model_bench(bin_dir: Path) -> str | None:
    try:
        out = subprocess.run([str(bin_dir / "ema_twin"), "bench", "--repeat", "3"], capture_output=True,
                             text=True, timeout=300).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    m = re.search(r"Table 2 hold\s+rtf\s+([\d.]+)\s+([\d.]+) ns", out)
    return f"{m.group(1)} x ({m.group(2)} ns/control step, best of 3)" if m else None


# --------------------------------------------------------------------------- main

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=30.0, help="live (or soak) window per run [s], default 30")
    ap.add_argument("--runs", type=int, default=3, help="runs per condition, default 3")
    ap.add_argument("--load", choices=("idle", "loaded", "both"), default="both",
                    help="live stream on an idle machine, with two busy loops, or both (default)")
    ap.add_argument("--busy-loops", type=int, default=2, help="busy loops of the loaded condition, default 2")
    ap.add_argument("--sched-priority", type=int, default=0,
                    help="run the live twins with -p node.sched_priority:=N (SCHED_FIFO)")
    ap.add_argument("--compare-sched", type=int, metavar="N",
                    help="run every live condition with normal scheduling and with SCHED_FIFO N")
    ap.add_argument("--fast-duration", type=float, default=10.0, help="fast-mode window per run [s], default 10")
    ap.add_argument("--fast-rates", default="100,1000", help="fast-mode topic rates [Hz of twin time]")
    ap.add_argument("--no-model-bench", action="store_true", help="skip `ema_twin bench` (the model alone)")
    ap.add_argument("--rate", type=float, default=1000.0, help="node.publish_rate of the realtime twin [Hz]")
    ap.add_argument("--soak", action="store_true", help="soak: realtime twin only, a row every --soak-interval s")
    ap.add_argument("--soak-interval", type=float, default=60.0, help="soak row period [s], default 60")
    ap.add_argument("--with-monitor", action="store_true", help="also run ema_monitor on the realtime twin")
    ap.add_argument("--no-fast", action="store_true", help="skip the fast-mode phase")
    ap.add_argument("--no-live", action="store_true", help="skip the live-stream phase")
    ap.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: a free one in 1..101)")
    ap.add_argument("--bin-dir", type=Path, default=RELEASE, help="where the release binaries are")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--log-dir", type=Path, default=Path("/tmp"), help="node logs go here")
    a = ap.parse_args()
    try:
        fast_rates = [float(x) for x in a.fast_rates.split(",") if x.strip()]
    except ValueError:
        ap.error("--fast-rates: comma-separated numbers")
    if not (a.duration > 0 and a.fast_duration > 0 and a.rate > 0 and a.soak_interval > 0 and a.runs >= 1
            and all(r > 0 for r in fast_rates) and a.busy_loops >= 0):
        ap.error("durations, rates, runs and interval must be > 0")
    for b in ("ema_twin",) + (("ema_monitor",) if a.with_monitor else ()):
        if not os.access(a.bin_dir / b, os.X_OK):
            ap.error(f"{a.bin_dir / b} missing: cargo build --release -p {b}")
    domain, _lock, env, context, node = ros_session(a.domain, f"bench_ros_{os.getpid()}")
    import rclpy
    report: dict = {"domain": domain, "loadavg": list(os.getloadavg()), "cpus": os.cpu_count(),
                    "cpu_model": cpu_model(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                    "command": " ".join([Path(sys.executable).name] + sys.argv)}
    started: list[Node] = []
    tag = os.getpid()
    say = (lambda m: None) if a.json else (lambda m: print(m, file=sys.stderr, flush=True))

    def twin(ns: str, args: list[str], log: str) -> Node:
        t = Node([str(a.bin_dir / "ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}", *args],
                 env, r"ema_twin: ready", a.log_dir / f"bench_{log}_{tag}.log")
        started.append(t)
        return t

    def stop_all() -> None:
        for p in reversed(started):
            p.stop()
        started.clear()

    def live_run(priority: int) -> dict:
        ns = "/bench_rt"
        args = ["-p", f"node.publish_rate:={a.rate}", "-p", "node.diagnostics_period:=0.5"]
        if priority:
            args += ["-p", f"node.sched_priority:={priority}"]
        t = twin(ns, args, "twin_rt")
        monitor = None
        if a.with_monitor:
            monitor = Node([str(a.bin_dir / "ema_monitor"), "--ros-args", "-r", f"__ns:={ns}"], env,
                           r"ema_monitor: ready", a.log_dir / f"bench_monitor_{tag}.log")
            started.append(monitor)
        result = realtime_phase(node, ns, a.duration, a.rate, t, monitor, a.soak_interval if a.soak else None)
        log = t.log.read_text(errors="replace")
        result["scheduling_log"] = [line for line in log.splitlines() if "scheduling" in line]
        stop_all()
        return result

    try:
        if a.soak:
            say(f"soak: realtime twin at {a.rate:g} Hz for {a.duration:g} s on domain {domain} ...")
            r = live_run(a.sched_priority)
            report["soak"] = r.pop("soak")
            report["live"] = [{"condition": "soak", "sched_priority": a.sched_priority, "rate_hz": a.rate,
                               "duration_s": a.duration, "runs": [r], "summary": summarise([r], LIVE_METRICS)}]
        elif not a.no_live:
            conditions = ["idle", "loaded"] if a.load == "both" else [a.load]
            priorities = [0, a.compare_sched] if a.compare_sched else [a.sched_priority]
            report["live"] = []
            for cond in conditions:
                for prio in priorities:
                    runs = []
                    with (BusyLoops(a.busy_loops) if cond == "loaded" else contextlib.nullcontext()):
                        for i in range(a.runs):
                            say(f"live stream, {cond}, sched_priority {prio}, run {i + 1}/{a.runs}: "
                                f"{a.duration:g} s at {a.rate:g} Hz on domain {domain} ...")
                            runs.append(live_run(prio))
                    report["live"].append({"condition": cond + (f" ({a.busy_loops} busy loops)" if cond == "loaded"
                                                                else ""),
                                           "sched_priority": prio, "rate_hz": a.rate, "duration_s": a.duration,
                                           "runs": runs, "summary": summarise(runs, LIVE_METRICS)})
        if not a.soak and not a.no_fast:
            report["fast"] = []
            for rate in fast_rates:
                runs = []
                for i in range(a.runs):
                    say(f"fast twin, topics at {rate:g} Hz, run {i + 1}/{a.runs}: {a.fast_duration:g} s ...")
                    f = twin("/bench_fast", ["-p", "node.time_mode:=fast", "-p", f"node.publish_rate:={rate}"],
                             "twin_fast")
                    r = fast_phase(node, a.fast_duration)
                    r["twin_cpu_s"] = f.cpu_s()
                    stop_all()
                    runs.append(r)
                report["fast"].append({"rate_hz": rate, "duration_s": a.fast_duration, "runs": runs,
                                       "rtf": mmm([r["real_time_factor"] for r in runs]),
                                       "target": 300 if rate <= 100 else 100})
            if not a.no_model_bench:
                say("model alone: ema_twin bench --repeat 3 ...")
                report["model_bench"] = model_bench(a.bin_dir)
        report["loadavg_end"] = list(os.getloadavg())
    finally:
        stop_all()
        node.destroy_node()
        rclpy.shutdown(context=context)
    if a.json:
        print(json.dumps(report, indent=1, default=str))
    else:
        print_table(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
