"""DDS-level interoperability of the nodes with stock Jazzy rclpy: the ros2-client fixes.

Each test checks what rclpy on rmw_fastrtps_cpp sees of the real nodes, and
fails with the pristine registry crates (`patches/README.md`):

* ``test_ros2client_*``: defects of ros2-client 0.12.1 (and the USER_DATA
  support in rustdds 0.15.1 that the type hashes need), fixed by
  ``patches/ros2-client-0.12.1/`` and ``patches/rustdds-0.15.1/01xx-*``.

Graph checks use a fresh rclpy context (a new DDS participant) per test, so
endpoints of nodes stopped by earlier tests (which a running participant keeps
for the 50 s lease) are not seen; they wait for real traffic first, and then
for the graph to settle.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from pathlib import Path

import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from conftest import call_service, wait_for_message

TWIN_READY = r"ema_twin: ready as (\S+)"
MONITOR_READY = r"ema_monitor: ready as (\S+)"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
# How long the graph is watched once the nodes are up: SEDP of a whole node
# (some 30 endpoints) takes well under a second on an idle machine.
SETTLE = 3.0


@contextlib.contextmanager
def fresh_node(ros_domain_id: int, name: str, **node_kwargs):
    """An rclpy node on a context (DDS participant) of its own."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=ros_domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node(name, context=context, **node_kwargs)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)


def start_twin(processes, release_binary, name: str, ns: str, *ros_args: str):
    argv = [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}", *ros_args]
    return processes.start(name, argv, ready=TWIN_READY)


def start_monitor(processes, release_binary, name: str, ns: str, *ros_args: str):
    argv = [release_binary("ema_monitor"), "--ros-args", "-r", f"__ns:={ns}", *ros_args]
    return processes.start(name, argv, ready=MONITOR_READY)


def wait_for_nodes(node, names: set[tuple[str, str]], timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while not names <= set(node.get_node_names_and_namespaces()):
        assert time.monotonic() < deadline, (names, node.get_node_names_and_namespaces())
        time.sleep(0.05)


def clock_types(node) -> list[str]:
    return dict(node.get_topic_names_and_types()).get("/clock", [])


# --------------------------------------------------------------------------- /clock (defect 2)

def test_ros2client_clock_has_one_type_in_fast_mode(release_binary, processes, ros_domain_id):
    """In ``node.time_mode: fast`` the twin publishes rosgraph_msgs/Clock on
    /clock; nothing may add a second type (ros2-client's spinner used to read
    /clock as builtin_interfaces/Time, which breaks ``ros2 topic echo``). A
    node with ``use_sim_time`` reads it as rosgraph_msgs/Clock, like rclpy."""
    ns = "/ifclk"
    start_twin(processes, release_binary, "twin_fast", ns, "-p", "node.time_mode:=fast")
    start_monitor(processes, release_binary, "monitor_sim", ns, "-p", "use_sim_time:=true")
    with fresh_node(ros_domain_id, "clock_types_probe") as node:
        wait_for_message(node, Clock, "/clock", timeout=15.0)
        wait_for_nodes(node, {("ema_twin", ns), ("ema_monitor", ns)})
        end = time.monotonic() + SETTLE
        seen = set()
        monitor_reader = None
        while time.monotonic() < end:
            seen.update(clock_types(node))
            for info in node.get_subscriptions_info_by_topic("/clock"):
                if (info.node_name, info.node_namespace) == ("ema_monitor", ns):
                    monitor_reader = info
            time.sleep(0.1)
        assert seen == {CLOCK_TYPE}, f"/clock types seen: {sorted(seen)}"
        assert monitor_reader is not None, "the use_sim_time monitor does not read /clock"
        assert monitor_reader.topic_type == CLOCK_TYPE


def test_ros2client_no_clock_topic_in_realtime_mode(release_binary, processes, ros_domain_id):
    """In real time nobody publishes /clock and no node uses sim time, so no
    /clock topic may appear in the graph at all."""
    ns = "/ifrt"
    start_twin(processes, release_binary, "twin_rt", ns)
    start_monitor(processes, release_binary, "monitor_rt", ns)
    with fresh_node(ros_domain_id, "clock_absent_probe") as node:
        wait_for_message(node, JointState, f"{ns}/joint_states", timeout=15.0)
        wait_for_nodes(node, {("ema_twin", ns), ("ema_monitor", ns)})
        end = time.monotonic() + SETTLE
        seen = set()
        while time.monotonic() < end:
            seen.update(clock_types(node))
            time.sleep(0.1)
        assert not seen, f"/clock is in the graph with types {sorted(seen)} though nobody publishes it"


# --------------------------------------------------------------------------- type hashes (defect 5)

def rosidl_type_hash(ros_type: str) -> str:
    """The RIHS01 hash rosidl generated for ``pkg/msg/Type``, ``pkg/srv/Type``
    or ``pkg/srv/Type_Request`` / ``_Response`` (``type_hashes`` in
    ``share/<pkg>/<kind>/<Type>.json`` of the interface package installed in
    the venv, where the ``ros-jazzy-*`` wheels and ``ema_msgs`` put it)."""
    pkg, kind, base = ros_type.split("/")
    if kind == "srv":
        for suffix in ("_Request", "_Response"):
            base = base.removesuffix(suffix)
    path = Path(sys.prefix) / "share" / pkg / kind / f"{base}.json"
    data = json.loads(path.read_text())
    for entry in data["type_hashes"]:
        if entry["type_name"] == ros_type:
            return entry["hash_string"]
    raise KeyError(ros_type)


def ros_type_of(dds_type: str) -> str:
    """``pkg::msg::dds_::Type_`` -> ``pkg/msg/Type``;
    ``pkg::srv::dds_::Type_Request_`` -> ``pkg/srv/Type_Request``."""
    pkg, kind, _dds, base = dds_type.split("::")
    return f"{pkg}/{kind}/{base[:-1]}"


def node_endpoints(node, nodes: set[tuple[str, str]]) -> list[tuple[str, str, object]]:
    """(DDS topic, kind, info) of every endpoint of ``nodes`` in the graph,
    topics and service request/reply topics alike."""
    found = []
    for topic, _types in node.get_topic_names_and_types(no_demangle=True):
        for kind, infos in (("publisher", node.get_publishers_info_by_topic(topic, no_mangle=True)),
                            ("subscription", node.get_subscriptions_info_by_topic(topic, no_mangle=True))):
            for info in infos:
                if (info.node_name, info.node_namespace) in nodes:
                    found.append((topic, kind, info))
    return found


def test_ros2client_type_hashes_equal_rosidls(release_binary, processes, ros_domain_id):
    """Every endpoint of twin and monitor announces its RIHS01 type hash, and
    it is rosidl's, as for rclpy's own endpoints (``ros2 topic info -v`` used
    to show ``Topic type hash: INVALID`` for all of them)."""
    ns = "/ifhash"
    start_twin(processes, release_binary, "twin_hash", ns)
    start_monitor(processes, release_binary, "monitor_hash", ns)
    ours = {("ema_twin", ns), ("ema_monitor", ns)}
    with fresh_node(ros_domain_id, "type_hash_probe") as node:
        # rclpy's own endpoints of the same kinds: the reference is right.
        probe_srv = node.create_service(Trigger, f"{ns}/probe_trigger", lambda _req, resp: resp)
        probe_pub = node.create_publisher(JointState, f"{ns}/probe_joint_states", 10)
        wait_for_message(node, JointState, f"{ns}/joint_states", timeout=15.0)
        wait_for_nodes(node, ours)
        time.sleep(SETTLE)
        endpoints = node_endpoints(node, ours)
        own = node_endpoints(node, {(node.get_name(), "/")})
        # rmw_fastrtps announces a service's request and reply types' hashes.
        assert {str(i.topic_type_hash) for t, _k, i in own if t.endswith("probe_triggerRequest")} \
            == {rosidl_type_hash("std_srvs/srv/Trigger_Request")}
        assert {str(i.topic_type_hash) for t, _k, i in own if t.endswith("probe_triggerReply")} \
            == {rosidl_type_hash("std_srvs/srv/Trigger_Response")}
        assert {str(i.topic_type_hash) for t, _k, i in own if t.endswith("probe_joint_states")} \
            == {rosidl_type_hash("sensor_msgs/msg/JointState")}
        node.destroy_service(probe_srv)
        node.destroy_publisher(probe_pub)

    topics = {t for t, _k, _i in endpoints}
    for must in (f"rt{ns}/joint_states", f"rq{ns}/ema/resetRequest", f"rr{ns}/ema/inject_faultReply",
                 f"rq{ns}/ema_twin/list_parametersRequest", "rt/rosout", "rt/parameter_events"):
        assert must in topics, f"{must} not among the nodes' endpoints: {sorted(topics)}"
    wrong = []
    for topic, kind, info in endpoints:
        want = rosidl_type_hash(ros_type_of(info.topic_type))
        got = str(info.topic_type_hash)
        if got != want:
            wrong.append(f"{info.node_name} {kind} {topic} [{info.topic_type}]: {got}, rosidl: {want}")
    assert not wrong, f"{len(wrong)} of {len(endpoints)} endpoints:\n" + "\n".join(wrong)


# --------------------------------------------------------------------------- first service reply (issue 9, item 8)

N_FRESH_CLIENTS = 12


def test_ros2client_fresh_clients_get_their_first_reply(release_binary, processes, ros_domain_id):
    """A fresh rclpy client (its own participant) that calls as soon as
    ``service_is_ready()`` must get the reply to that first request, without
    re-sending: the server may not answer before its reply writer has matched
    the client's reply reader, or the reply is lost."""
    ns = "/iffirst"
    start_twin(processes, release_binary, "twin_first", ns)
    service = f"{ns}/ema/reset"
    answered, lost = 0, []
    for i in range(N_FRESH_CLIENTS):
        with fresh_node(ros_domain_id, f"first_reply_{i}") as node:
            try:
                response = call_service(node, Trigger, service, Trigger.Request(), timeout=6.0, settle=0.0)
            except TimeoutError as e:
                lost.append(f"client {i}: {e}")
                continue
            assert response.success, response.message
            answered += 1
    assert answered == N_FRESH_CLIENTS, f"{answered}/{N_FRESH_CLIENTS} first replies arrived:\n" + "\n".join(lost)
