#!/usr/bin/env python3
"""Makes the flap-command bags of ``bags/`` (rosbag2, MCAP, written by the
``rosbags`` library's own writer, so they also test the project against a
foreign writer).

    .venv/bin/python scripts/make_bags.py [--out bags] [--force]

Every trajectory respects the twin's command limits (ema_twin/config/default.yaml):
|theta| <= control.theta_cmd_max = 0.14 rad, and ramps at RAMP_RATE = 0.0125 rad/s,
below the shaper's rate limit control.theta_rate_max = 0.015 rad/s, so the twin
tracks them without being rate-saturated; steps are small (5 mrad: the shaper
turns one into a 0.33 s ramp). Commands are sampled at RATE_HZ and stamped from
a fixed start time, so the output is byte-for-byte reproducible.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

THETA_MAX = 0.14        # control.theta_cmd_max [rad]
RATE_LIMIT = 0.015      # control.theta_rate_max [rad/s]
RAMP_RATE = 0.0125      # ramps of these bags [rad/s] (< RATE_LIMIT)
RATE_HZ = 20.0          # command rate [Hz]
T0_NS = 1_767_225_600_000_000_000  # 2026-01-01T00:00:00Z: fixed start, reproducible bags
FLAP = "/ema/flap_cmd"
LOAD = "/ema/load_cmd"
INF = QosTime(sec=9223372036, nsec=854775807)
QOS = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE,
          INF, INF, QosLiveliness.AUTOMATIC, INF, False)


def piecewise(points: list[tuple[float, float]], hz: float = RATE_HZ) -> list[tuple[float, float]]:
    """Samples a piecewise-linear trajectory ``[(t [s], theta [rad]), ...]`` at ``hz``."""
    out = []
    n = int(round(points[-1][0] * hz))
    for k in range(n + 1):
        t = k / hz
        for (ta, a), (tb, b) in zip(points, points[1:]):
            if ta <= t <= tb:
                v = a if tb == ta else a + (b - a) * (t - ta) / (tb - ta)
                break
        else:
            v = points[-1][1]
        out.append((t, round(v, 12)))
    return out


def ramp_time(a: float, b: float) -> float:
    return abs(b - a) / RAMP_RATE


def sweep() -> list[tuple[float, float]]:
    """0 -> +0.14 -> -0.14 -> 0 rad at RAMP_RATE, 1 s holds at the ends."""
    pts = [(0.0, 0.0), (1.0, 0.0)]
    for target in (THETA_MAX, -THETA_MAX, 0.0):
        t = pts[-1][0] + ramp_time(pts[-1][1], target)
        pts.append((t, target))
        pts.append((t + 1.0, target))
    return piecewise(pts)


def hold_steps() -> list[tuple[float, float]]:
    """Hold at 0 with 5 mrad steps every 2 s: 0, +5, +10, +5, 0, -5, 0 mrad."""
    levels = [0.0, 0.005, 0.010, 0.005, 0.0, -0.005, 0.0]
    out = []
    n = int(round(2.0 * len(levels) * RATE_HZ))
    for k in range(n + 1):
        t = k / RATE_HZ
        out.append((t, levels[min(int(t / 2.0 + 1e-9), len(levels) - 1)]))
    return out


def hardover_seq() -> list[tuple[float, float]]:
    """0 -> +0.07 (hold 1 s) -> +0.14 rad, then held 3 s at +0.14 (the hardover start)."""
    pts = [(0.0, 0.0), (0.5, 0.0)]
    for target, hold in ((0.07, 1.0), (THETA_MAX, 3.0)):
        t = pts[-1][0] + ramp_time(pts[-1][1], target)
        pts.append((t, target))
        pts.append((t + hold, target))
    return piecewise(pts)


BAGS = {
    "sweep_stroke": (sweep, "slow sweep over the full stroke: 0 -> +0.14 -> -0.14 -> 0 rad "
                            "at 0.0125 rad/s, 1 s holds at each end", None),
    "hold_steps": (hold_steps, "hold at 0 with 5 mrad steps every 2 s "
                               "(0, +5, +10, +5, 0, -5, 0 mrad); /ema/load_cmd: 0, then "
                               "+50 N m from 6 s to 10 s", [(0.0, 0.0), (6.0, 50.0), (10.0, 0.0)]),
    "hardover_seq": (hardover_seq, "0 -> +0.07 rad (1 s hold) -> +0.14 rad at 0.0125 rad/s, "
                                   "ends held 3 s at +0.14 rad (start of the hardover test)", None),
}


def check(name: str, traj: list[tuple[float, float]]) -> None:
    """Refuses a trajectory beyond the twin's limits (a bug in this script)."""
    for (ta, a), (tb, b) in zip(traj, traj[1:]):
        if abs(b) > THETA_MAX + 1e-12:
            raise SystemExit(f"{name}: |theta| = {abs(b)} > {THETA_MAX} rad at {tb} s")
        rate = abs(b - a) / (tb - ta)
        if rate > RATE_LIMIT + 1e-9 and abs(b - a) > 0.0051:
            raise SystemExit(f"{name}: {rate:.4f} rad/s at {tb} s beyond the rate limit "
                             f"(steps above 5 mrad not allowed)")


def write(path: Path, flap: list[tuple[float, float]], load) -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        cf = writer.add_connection(FLAP, "std_msgs/msg/Float64", typestore=store,
                                   offered_qos_profiles=[QOS])
        cl = None
        if load is not None:
            cl = writer.add_connection(LOAD, "std_msgs/msg/Float64", typestore=store,
                                       offered_qos_profiles=[QOS])
        msgs = [(t, cf, v) for t, v in flap]
        if cl is not None:
            msgs += [(t + 1e-3, cl, v) for t, v in load]  # 1 ms after the flap command
        for t, conn, v in sorted(msgs, key=lambda m: m[0]):
            raw = store.serialize_cdr(Float64(data=float(v)), "std_msgs/msg/Float64")
            writer.write(conn, T0_NS + int(round(t * 1e9)), raw)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "bags")
    ap.add_argument("--force", action="store_true", help="replace existing bags")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    for name, (make, what, load) in BAGS.items():
        traj = make()
        check(name, traj)
        path = a.out / name
        if path.exists():
            if not a.force:
                print(f"{path} exists (use --force to replace)", file=sys.stderr)
                return 1
            shutil.rmtree(path)
        write(path, traj, load)
        dur = traj[-1][0]
        print(f"{name}: {len(traj)} flap commands over {dur:.2f} s at {RATE_HZ:g} Hz, "
              f"final {traj[-1][1]:+.3f} rad: {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
