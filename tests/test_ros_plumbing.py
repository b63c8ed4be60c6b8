"""ema_ros plumbing, seen from real rclpy: the `echo_node` example (built here)
must take the standard --ros-args, publish and serve under its remapped names,
answer from rclpy, and stop cleanly within 1 s on SIGINT and SIGTERM."""

from __future__ import annotations

import signal
import time

import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

NS = "/left"
NODE = "foo"
READY = r"echo_node: ready as (\S+)"


@pytest.fixture(scope="module")
def echo_node(cargo_example):
    return cargo_example("ema_ros", "echo_node")


@pytest.fixture(scope="module")
def running(echo_node, module_processes):
    """One echo_node for the module: namespace /left, name foo, command topic remapped."""
    return module_processes.start(
        "echo_node",
        [echo_node, "--ros-args", "-r", f"__ns:={NS}", "-r", f"__node:={NODE}",
         "-r", "ema/flap_cmd:=cmd_in", "--"],
        ready=READY,
    )


def poll(predicate, timeout: float, interval: float = 0.05):
    """The first truthy value of predicate() within timeout, else None."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    return None


def test_node_name_and_namespace_follow_ros_args(running, ros):
    assert running.wait_for_output(READY).group(1) == f"{NS}/{NODE}"
    ros.wait_for_message(JointState, f"{NS}/joint_states")  # real traffic first
    assert poll(lambda: (NODE, NS) in ros.node.get_node_names_and_namespaces(), 5.0), \
        ros.node.get_node_names_and_namespaces()
    topics = dict(poll(lambda: [t for t in ros.node.get_topic_names_and_types()
                                if t[0] == f"{NS}/joint_states"], 5.0) or [])
    assert topics.get(f"{NS}/joint_states") == ["sensor_msgs/msg/JointState"]


def test_remapped_command_topic_is_echoed(running, ros):
    publisher = ros.node.create_publisher(Float64, f"{NS}/cmd_in", 10)
    try:
        with ros.reader(Float64, f"{NS}/echo") as echo:
            deadline = time.monotonic() + 10.0
            received = None
            while received is None and time.monotonic() < deadline:
                publisher.publish(Float64(data=0.25))
                received = echo.take(0.1)
        assert received is not None, "no echo of a command sent to the remapped /left/cmd_in"
        assert received.data == 0.25
    finally:
        ros.node.destroy_publisher(publisher)


def test_trigger_is_answered(running, ros):
    response = ros.call_service(Trigger, f"{NS}/ema/reset", Trigger.Request(), resend_every=1.0)
    assert response.success
    assert response.message.startswith("reset ")


def test_joint_states_arrive_at_1khz(running, ros):
    messages = ros.collect(JointState, f"{NS}/joint_states", duration=2.0)
    assert list(messages[0].name) == ["ema_motor", "ema_output"]
    sequence = [int(m.position[0]) for m in messages]
    assert sequence == sorted(sequence), "out of order"
    sent = sequence[-1] - sequence[0] + 1
    assert len(messages) >= 0.95 * sent, f"received {len(messages)} of {sent}"
    # The sender's rate, from its own stamps and sequence numbers.
    def stamp(m):
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
    rate = (sequence[-1] - sequence[0]) / (stamp(messages[-1]) - stamp(messages[0]))
    assert 900 <= rate <= 1100, f"publish rate {rate:.0f} Hz"


def test_parameter_sets_rate_and_is_served(echo_node, processes, ros):
    from rcl_interfaces.srv import GetParameters

    processes.start("echo_200", [echo_node, "--ros-args", "-r", "__node:=slow", "-r", "__ns:=/p",
                                 "-p", "rate_hz:=200"], ready=READY)
    messages = ros.collect(JointState, "/p/joint_states", duration=1.0)
    span = messages[-1].position[0] - messages[0].position[0]
    seconds = (messages[-1].header.stamp.sec - messages[0].header.stamp.sec
               + (messages[-1].header.stamp.nanosec - messages[0].header.stamp.nanosec) * 1e-9)
    assert 170 <= span / seconds <= 230, f"{span / seconds:.0f} Hz"
    response = ros.call_service(GetParameters, "/p/slow/get_parameters",
                                GetParameters.Request(names=["rate_hz"]), resend_every=1.0)
    assert [v.double_value for v in response.values] == [200.0]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_exit_within_one_second(sig, echo_node, processes, ros):
    node = processes.start(f"echo_{sig.name}", [echo_node, "--ros-args", "-r", f"__ns:=/{sig.name.lower()}"],
                           ready=READY)
    ros.wait_for_message(JointState, f"/{sig.name.lower()}/joint_states")
    start = time.monotonic()
    node.send_signal(sig)
    status = node.wait(timeout=5.0)
    elapsed = time.monotonic() - start
    assert status == 0, f"exit status {status}\n{node.stderr()}"
    assert elapsed <= 1.0, f"took {elapsed:.2f} s to stop"
    assert "echo_node: stopped" in node.stderr()


@pytest.mark.parametrize("args, env, needle", [
    (["--ros-args", "-p", "rate_hz:=fast"], {}, "rate_hz"),
    (["--ros-args", "-p", "no_such:=1"], {}, "no_such"),
    (["--ros-args", "--bogus"], {}, "--bogus"),
    (["--ros-args", "-r", "__ns:=left"], {}, "__ns:=left"),
    ([], {"ROS_DOMAIN_ID": "999"}, "ROS_DOMAIN_ID"),
], ids=["bad-param-type", "unknown-param", "unknown-flag", "relative-ns", "bad-domain"])
def test_bad_start_up_fails_with_a_clear_message(args, env, needle, echo_node, processes, ros_env):
    node = processes.start("echo_bad", [echo_node, *args], env={**ros_env, **env})
    status = node.wait(timeout=10.0)
    assert status == 2, f"exit status {status}"
    assert needle in node.stderr(), node.stderr()
