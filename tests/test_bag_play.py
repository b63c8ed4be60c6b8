"""`ema_twin play` and the bag options of the offline commands.

* bad bags (truncated, not MCAP, foreign MCAP profile) are refused with a clear
  error, exit status 2, and nothing is published;
* a bag written by the `rosbags` library's own writer is played with its timing;
* closed loop: a `bags/` bag played into a running twin while recording; the
  recorded output angle follows the rate-limited commands;
* offline `hold --cmd-bag --record` writes a bag `rosbags` reads.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from conftest import default_qos, read_rosbags

REPO = Path(__file__).resolve().parents[1]
READY = r"ema_twin: ready as (\S+)"
RECORDING = r"ema_twin record: recording (\d+) topic"
PLAYING = r"ema_twin play: playing (\d+) messages"
THETA_RATE = 0.015      # control.theta_rate_max [rad/s]
THETA_MAX = 0.14        # control.theta_cmd_max [rad]
INF = QosTime(sec=9223372036, nsec=854775807)
QOS = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE, INF, INF,
          QosLiveliness.AUTOMATIC, INF, False)


def write_rosbags_bag(path: Path, values: list[float], period_ns: int) -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/ema/flap_cmd", "std_msgs/msg/Float64", typestore=store,
                             offered_qos_profiles=[QOS])
        for i, v in enumerate(values):
            w.write(c, 1_700_000_000_000_000_000 + i * period_ns,
                    store.serialize_cdr(Float64(data=v), "std_msgs/msg/Float64"))


def flap_reader(ros, topic: str):
    from std_msgs.msg import Float64
    return ros.reader(Float64, topic, default_qos(1000))


# --------------------------------------------------------------------------- bad bags

def bad_bags(tmp: Path) -> dict[str, tuple[Path, str]]:
    good = REPO / "bags" / "hold_steps" / "hold_steps.mcap"
    truncated = tmp / "truncated.mcap"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    text = tmp / "notes.mcap"
    text.write_text("not a bag\n")
    foreign = tmp / "foreign.mcap"
    with open(foreign, "wb") as f:
        w = McapWriter(f)
        w.start(profile="", library="test")
        sid = w.register_schema("Cmd", "jsonschema", b"{}")
        cid = w.register_channel("/ema/flap_cmd", "json", sid)
        w.add_message(cid, log_time=1, publish_time=1, data=b'{"data": 0.1}')
        w.finish()
    return {"truncated": (truncated, "truncated"), "not_mcap": (text, "not an MCAP file"),
            "foreign": (foreign, "profile")}


@pytest.mark.parametrize("kind", ["truncated", "not_mcap", "foreign"])
def test_bad_bag_is_refused_and_nothing_published(kind, processes, release_binary, ros, tmp_path):
    path, expected = bad_bags(tmp_path)[kind]
    ns = f"/bad_{kind}"
    with flap_reader(ros, f"{ns}/ema/flap_cmd") as reader:
        p = processes.start("play", [release_binary("ema_twin"), "play", path, "--ros-args",
                                     "-r", f"__ns:={ns}"])
        assert p.wait(20) == 2, p.tail()
        err = p.stderr()
        assert expected in err and str(path.name) in err, err
        assert "panicked" not in err
        assert reader.take(1.0) is None, "a refused bag published something"


# --------------------------------------------------------------------------- foreign writer

def test_rosbags_written_bag_is_played_with_its_timing(processes, release_binary, ros, tmp_path):
    bag = tmp_path / "from_rosbags"
    values = [0.001 * i for i in range(40)]
    write_rosbags_bag(bag, values, 50_000_000)  # 20 Hz: 1.95 s of commands
    ns = "/play_foreign"
    rate = 2.0
    with flap_reader(ros, f"{ns}/ema/flap_cmd") as reader:
        p = processes.start("play", [release_binary("ema_twin"), "play", bag, "--rate", rate,
                                     "--wait-subscribers", "1", "--ros-args", "-r",
                                     f"__ns:={ns}"])
        got, times = [], []
        deadline = time.monotonic() + 20
        while len(got) < len(values) and time.monotonic() < deadline:
            m = reader.take(max(0.0, deadline - time.monotonic()))
            if m is None:
                break
            got.append(m.data)
            times.append(time.monotonic())
        assert p.wait(10) == 0, p.tail()
    assert got == values
    span = times[-1] - times[0]
    expected = (len(values) - 1) * 0.05 / rate
    # recorded timing, scaled: within scheduling jitter of the 2-core test machine
    assert abs(span - expected) < 0.25, (span, expected)


# --------------------------------------------------------------------------- closed loop

def rate_limited(commands: list[tuple[float, float]], t: float, theta0: float) -> float:
    """The shaper's demand at ``t``: the latest command reached at THETA_RATE, saturated."""
    theta, last_t, target = theta0, commands[0][0], theta0
    for tc, v in commands:
        if tc > t:
            break
        step = THETA_RATE * (tc - last_t)
        theta += max(-step, min(step, target - theta))
        target, last_t = max(-THETA_MAX, min(THETA_MAX, v)), tc
    step = THETA_RATE * (t - last_t)
    return theta + max(-step, min(step, target - theta))


LAG_S = 0.05            # position-loop lag allowed on a ramp [s] (loop bandwidth >= ~3 Hz)
LOAD_SETTLE_S = 0.5     # a load step's transient is over within this [s]
POSITION_THRESHOLD = 0.01  # monitors.position_threshold [rad]


def tracking(cmds, loads, joints, transport_s: float):
    """Largest distance of theta_o from the demand, outside and inside the load-step
    windows, and the allowance outside.

    The demand is :func:`rate_limited` anywhere within ``transport_s`` of the sample's
    stamp (the command's transport delay and the stamp-to-wall offset of a live twin:
    a time band, not an angle band). Outside the windows the allowance is the loop's
    lag behind a 0.015 rad/s ramp, THETA_RATE x LAG_S. Inside (from ``transport_s``
    before a change of /ema/load_cmd to LOAD_SETTLE_S after it) the torque step
    pushes the loop, which must only stay inside the position monitor's threshold."""
    changes = [t for (t, v), (_, prev) in zip(loads[1:], loads) if v != prev]
    outside = inside = 0.0
    for t, th in joints:
        band = [rate_limited(cmds, t + dt, 0.0) for dt in (-transport_s, 0.0, transport_s)]
        e = max(0.0, min(band) - th, th - max(band))
        if any(c - transport_s <= t <= c + LOAD_SETTLE_S for c in changes):
            inside = max(inside, e)
        else:
            outside = max(outside, e)
    return outside, inside, THETA_RATE * LAG_S


def test_closed_loop_bag_into_running_twin(processes, release_binary, tmp_path):
    ns = "/loop"
    out = tmp_path / "loop"
    bag = REPO / "bags" / "hold_steps"
    # Static load only: the Table 2 harmonics shake the output by ~2 mrad, which would
    # hide the tracking this test checks (the offline test holds the same condition).
    twin = processes.start("twin", [release_binary("ema_twin"), "run", "--ros-args",
                                    "-r", f"__ns:={ns}", "-p", "load.harmonics_enabled:=false"],
                           ready=READY)
    rec = processes.start("record", [release_binary("ema_twin"), "record", "-o", out,
                                     "joint_states", "ema/flap_cmd", "ema/load_cmd",
                                     "ema/monitor_flags",
                                     "--ros-args", "-r", f"__ns:={ns}"], ready=RECORDING)
    # twin + recorder subscribe to the commands. Both are RustDDS readers, which accept a
    # new writer's samples only 1-3 s after the writer has matched them (measured: 1-3
    # first samples lost with a 1-2 s delay, none with 4 s): hence --delay 4.
    play = processes.start("play", [release_binary("ema_twin"), "play", bag,
                                    "--wait-subscribers", "2", "--delay", "4.0", "--ros-args",
                                    "-r", f"__ns:={ns}"], ready=PLAYING, ready_timeout=20)
    assert play.wait(40) == 0, play.tail()
    time.sleep(1.0)  # the last step settles
    rec.send_signal(signal.SIGINT)
    assert rec.wait(10) == 0, rec.tail()
    assert twin.is_running()
    data = read_rosbags(out)
    cmds = [(t * 1e-9, m.data) for t, m in data[f"{ns}/ema/flap_cmd"]]
    loads = [(t * 1e-9, m.data) for t, m in data[f"{ns}/ema/load_cmd"]]
    # Every played command in order, except that a RustDDS reader may miss the first
    # sample(s) of a writer it has only just matched (a known limit, see docs/bags.md).
    bag_values = [m.data for _, m in read_rosbags(bag)["/ema/flap_cmd"]]
    missed = len(bag_values) - len(cmds)
    assert 0 <= missed <= 3 and [v for _, v in cmds] == bag_values[missed:], missed
    assert len(loads) == 3, "the recorder saw every load command"
    joints = [(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.position[1])
              for _, m in data[f"{ns}/joint_states"]]
    window = [(t, th) for t, th in joints if cmds[0][0] <= t <= cmds[-1][0] + 1.0]
    assert len(window) > 10_000
    # transport: the recorder's receive time vs the twin's (both get the same sample
    # within milliseconds; the twin's stamps may run up to tens of ms behind wall time)
    outside, inside, tol = tracking(cmds, loads, window, transport_s=0.1)
    assert outside < tol, f"max |theta_o - demand| = {outside:.5f} rad > {tol:.5f}"
    assert inside < POSITION_THRESHOLD, inside
    # and it moved: the +10 mrad level was reached
    assert max(th for _, th in window) > 0.0095
    flags = data[f"{ns}/ema/monitor_flags"]
    assert not any(m.fault_detected for _, m in flags)


# --------------------------------------------------------------------------- offline

def test_offline_hold_with_cmd_bag_records_a_readable_bag(release_binary, tmp_path):
    out = tmp_path / "offline"
    t_end = 15.0
    r = subprocess.run([str(release_binary("ema_twin")), "hold", "-p", "scenario.theta_o=0.0",
                        "--loads", "static", "--t-end", str(t_end), "--cmd-bag",
                        str(REPO / "bags" / "hold_steps"), "--record", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "281 flap and 3 load commands" in r.stderr
    data = read_rosbags(out)
    joints = data["/joint_states"]
    assert len(joints) == int(t_end * 1000)  # node.publish_rate 1 kHz of sim time
    assert [t for t, _ in joints[:3]] == [0, 1_000_000, 2_000_000]
    for topic in ("/ema/currents", "/ema/stator_temperature", "/ema/monitor_flags", "/clock"):
        assert len(data[topic]) == len(joints), topic
    assert len(data["/ema/flap_cmd"]) == 281 and len(data["/ema/load_cmd"]) == 3
    assert data["/diagnostics"], "no diagnostics"
    # the model followed the commands: the same tolerance as the closed loop minus transport
    cmds = [(t * 1e-9, m.data) for t, m in data["/ema/flap_cmd"]]
    loads = [(t * 1e-9, m.data) for t, m in data["/ema/load_cmd"]]
    outside, inside, tol = tracking(cmds, loads, [(t * 1e-9, m.position[1]) for t, m in joints],
                                    transport_s=0.0)
    assert outside < tol and inside < POSITION_THRESHOLD, (outside, inside, tol)
    assert not any(m.fault_detected for _, m in data["/ema/monitor_flags"])
    # a second run is identical (deterministic)
    out2 = tmp_path / "offline2"
    r2 = subprocess.run([str(release_binary("ema_twin")), "hold", "-p", "scenario.theta_o=0.0",
                         "--loads", "static", "--t-end", str(t_end), "--cmd-bag",
                         str(REPO / "bags" / "hold_steps"), "--record", str(out2)],
                        capture_output=True, text=True, timeout=300)
    assert r2.returncode == 0
    a = read_rosbags(out2)["/joint_states"]
    assert [m.position[1] for _, m in a] == [m.position[1] for _, m in joints]


def test_offline_refuses_existing_record_dir_and_bad_cmd_bag(release_binary, tmp_path):
    exe = str(release_binary("ema_twin"))
    d = tmp_path / "exists"
    d.mkdir()
    r = subprocess.run([exe, "hold", "--t-end", "0.1", "--record", str(d)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "already exists" in r.stderr, r.stderr
    bad = tmp_path / "bad.mcap"
    bad.write_text("x")
    r = subprocess.run([exe, "transient", "--cmd-bag", str(bad)], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "not an MCAP file" in r.stderr, r.stderr
