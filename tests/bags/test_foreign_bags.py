"""Bags written by others, read by the project's reader (``ema_bag`` via
``bag_dump``): a rosbag2 bag written by the ``rosbags`` library, and files that
are not rosbag2 bags at all."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

FLAP = "/ema/flap_cmd"
JOINTS = "/joint_states"
T0 = 1_710_000_000_123_456_789
INF = QosTime(sec=9223372036, nsec=854775807)


def qos(reliability: QosReliability, depth: int) -> Qos:
    return Qos(QosHistory.KEEP_LAST, depth, reliability, QosDurability.VOLATILE, INF, INF,
               QosLiveliness.AUTOMATIC, INF, False)


def write_rosbags_bag(path: Path, compressed: bool) -> list[dict]:
    """A rosbag2 bag (version 9, MCAP) written by rosbags; returns what it holds."""
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    JointState = store.types["sensor_msgs/msg/JointState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    import numpy as np

    written = []
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compressed:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        flap = writer.add_connection(FLAP, "std_msgs/msg/Float64", typestore=store,
                                     offered_qos_profiles=[qos(QosReliability.RELIABLE, 10)])
        joints = writer.add_connection(JOINTS, "sensor_msgs/msg/JointState", typestore=store,
                                       offered_qos_profiles=[qos(QosReliability.BEST_EFFORT, 7)])
        for i in range(60):
            t = T0 + i * 20_000_000
            value = -0.3 + 0.01 * i
            raw = store.serialize_cdr(Float64(data=value), "std_msgs/msg/Float64")
            writer.write(flap, t, raw)
            written.append({"topic": FLAP, "log_time": t, "raw": bytes(raw), "value": {"data": value}})
            tj = t + 10_000_000
            msg = JointState(
                header=Header(stamp=Time(sec=tj // 10**9, nanosec=tj % 10**9), frame_id="base"),
                name=["ema_motor", "ema_output"],
                position=np.array([value * 100.0, value]),
                velocity=np.array([float(i), i / 100.0]),
                effort=np.array([0.5, -0.25 * i]))
            raw = store.serialize_cdr(msg, "sensor_msgs/msg/JointState")
            writer.write(joints, tj, raw)
            written.append({"topic": JOINTS, "log_time": tj, "raw": bytes(raw), "value": {
                "stamp_sec": tj // 10**9, "stamp_nanosec": tj % 10**9, "frame_id": "base",
                "name": ["ema_motor", "ema_output"], "position": [value * 100.0, value],
                "velocity": [float(i), i / 100.0], "effort": [0.5, -0.25 * i]}})
    return written


@pytest.mark.parametrize("compressed", [False, True], ids=["plain", "zstd-chunks"])
def test_project_reads_rosbags_bag(bag_tools, tmp_path, compressed):
    bag = tmp_path / "from_rosbags"
    written = write_rosbags_bag(bag, compressed)
    dump = bag_tools.read(bag)
    assert dump["library"].startswith("rosbags")
    assert dump["message_count"] == 120
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    topics = {t["name"]: t for t in dump["topics"]}
    assert set(topics) == {FLAP, JOINTS}
    for name, type_name, reliability, depth in [
            (FLAP, "std_msgs/msg/Float64", "reliable", 10),
            (JOINTS, "sensor_msgs/msg/JointState", "best_effort", 7)]:
        t = topics[name]
        assert t["type"] == type_name and t["schema_encoding"] == "ros2msg"
        assert t["type_hash"] == jazzy.hash_rihs01(type_name)
        assert t["message_count"] == 60
        assert t["qos"] == [{"history": "keep_last", "depth": depth,
                             "reliability": reliability, "durability": "volatile"}]
    assert "MSG: std_msgs/Header" in topics[JOINTS]["schema_text"]
    got = dump["messages"]
    assert len(got) == len(written)
    for g, w in zip(got, written):
        assert (g["topic"], g["log_time"]) == (w["topic"], w["log_time"])
        assert bytes.fromhex(g["cdr_hex"]) == w["raw"]
        assert g["value"] == w["value"]


def test_project_reads_rosbags_mcap_file_without_metadata_yaml(bag_tools, tmp_path):
    bag = tmp_path / "bare"
    written = write_rosbags_bag(bag, compressed=False)
    (bag / "metadata.yaml").unlink()
    dump = bag_tools.read(bag / "bare.mcap")
    assert [m["log_time"] for m in dump["messages"]] == [w["log_time"] for w in written]
    # The type hash comes from the rosbag2 metadata record inside the MCAP file.
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    assert {t["name"]: t["type_hash"] for t in dump["topics"]} == {
        FLAP: jazzy.hash_rihs01("std_msgs/msg/Float64"),
        JOINTS: jazzy.hash_rihs01("sensor_msgs/msg/JointState")}


def test_not_an_mcap_file(bag_tools, tmp_path):
    path = tmp_path / "notes.mcap"
    path.write_text("this is not a bag\n")
    r = bag_tools.dump(path)
    assert r.returncode == 2
    assert "not an MCAP file" in r.stderr and "notes.mcap" in r.stderr, r.stderr


def foreign_mcap(path: Path, profile: str, schema_encoding: str, message_encoding: str) -> None:
    with path.open("wb") as f:
        w = McapWriter(f)
        w.start(profile=profile, library="test")
        sid = w.register_schema("pkg/msg/T", schema_encoding, b"float64 data\n")
        cid = w.register_channel("/t", message_encoding, sid)
        w.add_message(cid, log_time=1, data=b"\x00\x01\x00\x00" + bytes(8), publish_time=1)
        w.finish()


@pytest.mark.parametrize("profile,schema_enc,msg_enc,needle", [
    ("ros1", "ros1msg", "ros1", 'profile "ros1"'),
    ("", "jsonschema", "json", 'profile ""'),
    ("ros2", "ros2msg", "json", 'message encoding "json"'),
    ("ros2", "protobuf", "cdr", 'schema encoding "protobuf"'),
])
def test_foreign_mcap_is_refused(bag_tools, tmp_path, profile, schema_enc, msg_enc, needle):
    path = tmp_path / "foreign.mcap"
    foreign_mcap(path, profile, schema_enc, msg_enc)
    r = bag_tools.dump(path)
    assert r.returncode == 2
    assert needle in r.stderr and "foreign.mcap" in r.stderr, r.stderr


def test_foreign_mcap_with_rosbag2_encodings_is_read(bag_tools, tmp_path):
    """The control for the test above: the same file with rosbag2's encodings reads."""
    path = tmp_path / "ok.mcap"
    foreign_mcap(path, "ros2", "ros2msg", "cdr")
    dump = bag_tools.read(path)
    assert [m["value"] for m in dump["messages"]] == [None]
    assert dump["topics"][0]["type"] == "pkg/msg/T"
