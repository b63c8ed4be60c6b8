#!/usr/bin/env python3
"""The live demo of the EMA node suite, driven from rclpy (``scripts/demo.sh`` runs it).

Run with the venv's python after ``cargo build --release -p ema_twin -p ema_monitor``::

    .venv/bin/python scripts/demo_live.py                  # writes out/demo/
    .venv/bin/python scripts/demo_live.py --move 0.08 --vq 28 --out /tmp/demo

What it does, on a free ROS_DOMAIN_ID, in namespace ``/demo``:

1. starts the suite (``launch-scripts/ema_suite.sh``: ``ema_twin run`` in real
   time and ``ema_monitor``) and a recorder (``ema_twin record``) writing the
   suite's topics (the twin's, its MON lane's flags and both nodes'
   diagnostics) to ``OUT/bag``;
2. commands a move: streams ``--move`` rad on ``/demo/ema/flap_cmd`` at 20 Hz
   (a set point, as a flight-control computer sends it) until ``θo`` has
   settled on it: its mean over the last 0.5 s within 6 mrad of the command
   (the Table 2 static load holds the output about 3.4 mrad off, and its
   harmonics move it by up to ±3.2 mrad about that mean);
3. injects the control hardover (``vq = --vq``, ``vd = --vd`` V, now) through
   ``/demo/ema/inject_fault``;
4. prints both lanes' detections with their times: the twin's MON lane
   (``/demo/ema/monitor_flags``) and ``ema_monitor``
   (``/demo/ema_monitor/monitor_flags``), each the monitor that confirmed
   first and its ``fault_detected_stamp`` (t from the first joint state), and
   the time from the fault;
5. stops recorder and suite with SIGINT and checks they exit 0;
6. draws the run from the bag (``ema_twin plot``) into ``OUT/run.png``.

Exit status 0 when every step worked and both lanes detected the fault.
"""

from __future__ import annotations

import argparse
import collections
import math
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_ros import RELEASE, ROOT, Node, Reader, ns_of, qos, ros_session  # noqa: E402

NS = "/demo"
SETTLED = 6e-3  # [rad]: |mean θo over SETTLE_WINDOW - command|: the Table 2 hold error is ~3.4 mrad
SETTLE_WINDOW = 0.5  # [s] of twin time


def say(text: str) -> None:
    print(f"demo: {text}", flush=True)


def call(node, srv_type, name: str, request, probe, timeout: float = 10.0):
    """One call of ``name``, sent once ``probe`` (a request the server refuses,
    changing nothing) has been answered: a fresh client's first reply can be
    lost while the server's reply writer has not matched it yet."""
    from rclpy.impl.implementation_singleton import rclpy_implementation as impl
    client = node.create_client(srv_type, name)
    try:
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise SystemExit(f"demo: no server for {name} within {timeout} s")
            time.sleep(0.02)
        wait_set = impl.WaitSet(0, 0, 0, 1, 0, 0, node.context.handle)

        def answer(what, every: float | None):
            with client.handle:
                seqs = {client.handle.send_request(what)}
            last = time.monotonic()
            while time.monotonic() < deadline:
                with client.handle:
                    header, response = client.handle.take_response(srv_type.Response)
                if header is not None and header.request_id.sequence_number in seqs:
                    return response
                if every is not None and time.monotonic() - last >= every:
                    with client.handle:
                        seqs.add(client.handle.send_request(what))
                    last = time.monotonic()
                wait_set.clear_entities()
                wait_set.add_client(client.handle)
                wait_set.wait(int(0.05 * 1e9))
            raise SystemExit(f"demo: {name} did not answer within {timeout} s")

        answer(probe, 0.5)
        return answer(request, None)
    finally:
        node.destroy_client(client)


def stop(p: Node, grace: float) -> int:
    """SIGINT, then SIGKILL after ``grace`` s (the recorder finishes its bag first)."""
    import signal
    import subprocess as sp
    if p.popen.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.popen.wait(grace)
        except sp.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
    return p.stop()


class Lanes:
    """The two MonitorFlags streams and the state, read without an executor."""

    def __init__(self, node):
        from ema_msgs.msg import MonitorFlags
        from sensor_msgs.msg import JointState
        # Small keep-last depths: the streams run at 1 kHz and only their latest
        # samples matter here (detection is latched in MonitorFlags), so on a busy
        # machine Fast DDS drops the older ones instead of this process
        # deserialising every message and falling behind.
        self.joints = Reader(node, JointState, f"{NS}/joint_states", qos(20))
        self.lanes = {
            "twin MON lane": Reader(node, MonitorFlags, f"{NS}/ema/monitor_flags", qos(5)),
            "ema_monitor": Reader(node, MonitorFlags, f"{NS}/ema_monitor/monitor_flags", qos(5)),
        }
        self.theta_o = None
        self.window: collections.deque[tuple[int, float]] = collections.deque()  # (stamp ns, θo)
        self.stamp_ns = None
        self.start_ns = None  # stamp of the first joint state: the run's t = 0
        self.seen: set[str] = set()
        self.detections: dict[str, object] = {}

    def settled_on(self, target: float) -> bool:
        """Whether the mean θo over the last SETTLE_WINDOW s of twin time is within SETTLED of ``target``."""
        if not self.window or self.window[-1][0] - self.window[0][0] < 0.95 * SETTLE_WINDOW * 1e9:
            return False
        mean = sum(x for _, x in self.window) / len(self.window)
        return abs(mean - target) < SETTLED

    def poll(self, wait: float = 0.005) -> None:
        got = False
        while (m := self.joints.take()) is not None:
            i = [k for k, n in enumerate(m.name) if n.endswith("ema_output")]
            if i:
                self.theta_o = m.position[i[0]]
                self.stamp_ns = ns_of(m.header.stamp)
                self.window.append((self.stamp_ns, self.theta_o))
                while self.stamp_ns - self.window[0][0] > SETTLE_WINDOW * 1e9:
                    self.window.popleft()
                self.start_ns = self.start_ns or self.stamp_ns
            got = True
        for lane, reader in self.lanes.items():
            while (f := reader.take()) is not None:
                self.seen.add(lane)
                if f.fault_detected and lane not in self.detections:
                    self.detections[lane] = f
                got = True
        if not got:
            self.joints.wait(wait)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "demo", help="output directory (default out/demo)")
    ap.add_argument("--move", type=float, default=0.05, help="commanded flap deflection [rad], default 0.05")
    ap.add_argument("--vq", type=float, default=-28.0, help="hardover quadrature voltage [V], default -28")
    ap.add_argument("--vd", type=float, default=0.0, help="hardover direct voltage [V], default 0")
    ap.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: a free one in 1..101)")
    ap.add_argument("--bin-dir", type=Path, default=RELEASE, help="where the release binaries are")
    a = ap.parse_args()
    for b in ("ema_twin", "ema_monitor"):
        if not os.access(a.bin_dir / b, os.X_OK):
            ap.error(f"{a.bin_dir / b} missing: cargo build --release -p {b}")
    bag = a.out / "bag"
    if bag.exists():
        subprocess.run(["rm", "-rf", str(bag)], check=True)
    a.out.mkdir(parents=True, exist_ok=True)
    domain, _lock, env, context, node = ros_session(a.domain, f"ema_demo_{os.getpid()}")
    import rclpy
    from ema_msgs.srv import InjectFault
    from std_msgs.msg import Float64
    started: list[Node] = []
    ok = True
    try:
        say(f"starting twin + monitor in {NS} on ROS_DOMAIN_ID {domain} (logs in {a.out})")
        suite = Node(["bash", str(ROOT / "launch-scripts" / "ema_suite.sh"), "--ns", NS, "--domain", str(domain),
                      "--bin-dir", str(a.bin_dir)], env, r"ema_monitor: ready", a.out / "suite.log")
        started.append(suite)
        recorder = Node([str(a.bin_dir / "ema_twin"), "record", "-o", str(bag),
                         "--ros-args", "-r", f"__ns:={NS}"],
                        env, r"ema_twin record: recording", a.out / "record.log")
        started.append(recorder)
        lanes = Lanes(node)
        cmd = node.create_publisher(Float64, f"{NS}/ema/flap_cmd", qos(10))
        deadline = time.monotonic() + 20.0
        while lanes.theta_o is None or len(lanes.seen) < 2:
            lanes.poll(0.05)
            if time.monotonic() > deadline:
                raise SystemExit("demo: no joint states / monitor flags within 20 s")
        say(f"both nodes up: θo = {lanes.theta_o:+.5f} rad, monitor flags from both lanes")

        say(f"commanding θ = {a.move:+.3f} rad on {NS}/ema/flap_cmd (20 Hz set point stream)")
        t_move = time.monotonic()
        next_cmd = 0.0
        move_start = None
        while True:
            now = time.monotonic()
            if now >= next_cmd:
                cmd.publish(Float64(data=a.move))
                next_cmd = now + 0.05
            lanes.poll()
            if move_start is None and lanes.stamp_ns is not None:
                move_start = lanes.stamp_ns
                lanes.window.clear()  # the window starts with the move
            if lanes.settled_on(a.move):
                break
            if now - t_move > 30.0:
                raise SystemExit(f"demo: θo = {lanes.theta_o} did not settle on {a.move} within 30 s")
        say(f"move done in {time.monotonic() - t_move:.2f} s: θo = {lanes.theta_o:+.5f} rad")

        say(f"injecting the control hardover (vq = {a.vq:g} V, vd = {a.vd:g} V) through {NS}/ema/inject_fault")
        hardover = InjectFault.Request.HARDOVER
        reply = call(node, InjectFault, f"{NS}/ema/inject_fault",
                     InjectFault.Request(kind=hardover, vq=a.vq, vd=a.vd, delay=0.0),
                     probe=InjectFault.Request(kind=hardover, vq=math.nan, vd=0.0, delay=0.0))
        if not reply.accepted:
            raise SystemExit(f"demo: inject_fault refused: {reply.message}")
        t_fault = ns_of(reply.fault_stamp)
        t0 = lanes.start_ns
        say(f"hardover acts at t = {(t_fault - t0) * 1e-9:.4f} s (twin time from the first joint state)")
        deadline = time.monotonic() + 5.0
        while len(lanes.detections) < 2 and time.monotonic() < deadline:
            cmd.publish(Float64(data=a.move))
            lanes.poll(0.05)
        for lane in ("twin MON lane", "ema_monitor"):
            f = lanes.detections.get(lane)
            if f is None:
                say(f"{lane:<14} NO DETECTION within 5 s")
                ok = False
                continue
            at = ns_of(f.fault_detected_stamp)
            after = f" = fault + {(at - t_fault) * 1e-6:.1f} ms"
            say(f"{lane:<14} fault confirmed by {f.first_monitor} at t = {(at - t0) * 1e-9:.4f} s{after}; "
                f"inverter {'on' if f.inverter_enabled else 'off'}, damper {'on' if f.damper_active else 'off'}")
        end = time.monotonic() + 1.0
        while time.monotonic() < end:  # the reaction, into the bag
            lanes.poll(0.05)
        node.destroy_publisher(cmd)

        say("stopping (SIGINT): recorder, then the suite")
        for p, what, grace in ((recorder, "recorder", 30.0), (suite, "suite", 10.0)):
            status = stop(p, grace)
            started.remove(p)
            say(f"{what} exited with status {status}")
            ok = ok and status == 0
        png = a.out / "run.png"
        plot = subprocess.run([str(a.bin_dir / "ema_twin"), "plot", str(bag), "-o", str(png),
                               "--title", "EMA node suite: move, then control hardover (from the bag)"],
                              capture_output=True, text=True)
        sys.stdout.write(plot.stdout)
        sys.stderr.write(plot.stderr)
        ok = ok and plot.returncode == 0
        say(f"bag {bag}, plot {png}" if ok else "FAILED (see above)")
    finally:
        for p in reversed(started):
            p.stop()
        node.destroy_node()
        rclpy.shutdown(context=context)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
