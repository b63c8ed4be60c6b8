"""Parameter descriptors of both nodes, as rclpy sees them over DDS (defect 6 of issue 9).

``describe_parameters`` must report what the nodes do: every parameter is
read-only (a set is refused), has a one-line description, and a numeric
parameter has the range the node's own checks accept: its bounds start the
node, a value just outside is refused (at start-up, and by a set).

Replies of more than ~1.2 KB are fragmented, and a fragmentation defect of
RustDDS 0.15.1 (fixed by the project's rustdds patch) makes Fast DDS drop
them; the tests ask in batches of ``BATCH`` names, whose replies stay small.
``test_describe_all_names_at_once`` asks for every name in one request and
needs that fix.
"""

from __future__ import annotations

import math

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

from conftest import assert_refused_at_start

BATCH = 4  # names per describe request: replies well under one fragment

NODES = {
    "ema_twin": (["run"], r"ema_twin: ready", "/pd_twin", "ema_twin"),
    "ema_monitor": ([], r"ema_monitor: ready", "/pd_mon", "ema_monitor"),
}


@pytest.fixture(scope="module", params=sorted(NODES))
def node(request, release_binary, module_processes):
    """One running node (twin or monitor) in its own namespace: (binary, fqn)."""
    binary = request.param
    sub, ready, ns, name = NODES[binary]
    module_processes.start(f"{binary}_params", [release_binary(binary), *sub, "--ros-args", "-r", f"__ns:={ns}",
                                                "--log-level", "warn"], ready=ready, ready_timeout=20.0)
    return binary, f"{ns}/{name}"


def groups(repo_root) -> list[str]:
    """The parameter groups: the top-level keys of the shipped default file, and ``node``."""
    import yaml
    text = (repo_root / "ema_twin" / "config" / "default.yaml").read_text()
    doc = yaml.safe_load(text)["/**/ema_twin"]["ros__parameters"]
    return sorted(set(doc) | {"node"})


def names_of(ros, fqn: str, repo_root) -> list[str]:
    """Every parameter name, listed group by group (each reply stays small)."""
    top = ros.call_service(ListParameters, f"{fqn}/list_parameters",
                           ListParameters.Request(depth=1), resend_every=1.0).result
    names = list(top.names)
    for g in groups(repo_root):
        r = ros.call_service(ListParameters, f"{fqn}/list_parameters",
                             ListParameters.Request(prefixes=[g], depth=0), resend_every=1.0).result
        names.extend(r.names)
    return sorted(set(names))


def describe(ros, fqn: str, names: list[str]) -> dict:
    out = {}
    for i in range(0, len(names), BATCH):
        chunk = names[i:i + BATCH]
        r = ros.call_service(DescribeParameters, f"{fqn}/describe_parameters",
                             DescribeParameters.Request(names=chunk), resend_every=1.0)
        assert [d.name for d in r.descriptors] == chunk
        out.update({d.name: d for d in r.descriptors})
    return out


def value_of(ptype: int, x) -> ParameterValue:
    if ptype == ParameterType.PARAMETER_DOUBLE:
        return ParameterValue(type=ptype, double_value=float(x))
    return ParameterValue(type=ptype, integer_value=int(x))


def test_every_parameter_is_read_only_described_and_ranged(node, ros, repo_root):
    binary, fqn = node
    names = names_of(ros, fqn, repo_root)
    assert "use_sim_time" in names and "node.diagnostics_period" in names and len(names) > 10
    d = describe(ros, fqn, names)
    got = ros.call_service(GetParameters, f"{fqn}/get_parameters",
                           GetParameters.Request(names=names[:BATCH]), resend_every=1.0)
    for name, v in zip(names[:BATCH], got.values):
        assert d[name].type == v.type, name
    numeric = 0
    for name, x in d.items():
        assert x.read_only, f"{name} is not described read-only"
        assert x.description.strip() and "\n" not in x.description, f"{name}: {x.description!r}"
        if x.type == ParameterType.PARAMETER_DOUBLE:
            assert len(x.floating_point_range) == 1, name
            r = x.floating_point_range[0]
            assert r.from_value <= r.to_value and math.isfinite(r.from_value) and math.isfinite(r.to_value)
            numeric += 1
        elif x.type == ParameterType.PARAMETER_INTEGER:
            assert len(x.integer_range) == 1, name
            assert x.integer_range[0].from_value <= x.integer_range[0].to_value
            numeric += 1
        else:
            assert not x.floating_point_range and not x.integer_range, name
    assert numeric >= 10
    # Units are in the descriptions, and known ranges are the validation's.
    assert "[s]" in d["node.diagnostics_period"].description
    assert d["monitors.osm_count"].integer_range[0].from_value == 1
    assert d["monitors.osm_threshold"].floating_point_range[0].from_value > 0.0
    if binary == "ema_twin":
        assert "[Ω]" in d["motor.r"].description
        assert d["sim.substeps"].integer_range[0].to_value == 1000
        assert d["drivetrain.theta_stop"].floating_point_range[0].from_value == 0.14
        assert d["node.publish_rate"].floating_point_range[0].to_value == 1e4
    else:
        r = d["node.input_timeout"].floating_point_range[0]
        assert r.to_value == 3600.0 and 0.0 < r.from_value < 1e-300


def test_sets_are_refused_inside_and_outside_the_range(node, ros):
    _, fqn = node
    name = "node.diagnostics_period"
    r = describe(ros, fqn, [name])[name].floating_point_range[0]
    for x in (r.to_value, (r.from_value + r.to_value) / 2, r.to_value * 2, -1.0):
        res = ros.call_service(SetParameters, f"{fqn}/set_parameters", SetParameters.Request(
            parameters=[Parameter(name=name, value=value_of(ParameterType.PARAMETER_DOUBLE, x))]))
        assert not res.results[0].successful, x
        assert "read-only" in res.results[0].reason
    got = ros.call_service(GetParameters, f"{fqn}/get_parameters", GetParameters.Request(names=[name]),
                           resend_every=1.0)
    assert got.values[0].double_value == 1.0, "a refused set changed nothing"


# Ranges against start-up: the bounds start the node, one step outside is refused.
CASES = [
    ("ema_twin", "sim.substeps", ParameterType.PARAMETER_INTEGER),
    ("ema_twin", "drivetrain.theta_stop", ParameterType.PARAMETER_DOUBLE),
    ("ema_monitor", "node.cmd_timeout", ParameterType.PARAMETER_DOUBLE),
    ("ema_monitor", "monitors.position_count", ParameterType.PARAMETER_INTEGER),
]


@pytest.mark.parametrize("binary, name, ptype", CASES, ids=[f"{b}-{n}" for b, n, _ in CASES])
def test_range_bounds_are_what_start_up_accepts(binary, name, ptype, node, ros, release_binary, processes):
    running, fqn = node
    if running != binary:
        pytest.skip(f"checked with the {binary} module node")
    d = describe(ros, fqn, [name])[name]
    if ptype == ParameterType.PARAMETER_DOUBLE:
        r = d.floating_point_range[0]
        outside = [math.nextafter(r.from_value, -math.inf), math.nextafter(r.to_value, math.inf)]
        inside = [r.from_value, r.to_value]
        fmt = repr
    else:
        r = d.integer_range[0]
        outside = [r.from_value - 1, r.to_value + 1]
        inside = [r.from_value, min(r.to_value, 10**6)]
        fmt = str
    sub, ready, _, _ = NODES[binary]
    for x in outside:
        if ptype == ParameterType.PARAMETER_INTEGER and not -2**63 <= x < 2**63:
            continue
        proc = processes.start(f"{binary}_out", [release_binary(binary), *sub, "--ros-args", "-r", "__ns:=/pd_out",
                                                 "-p", f"{name}:={fmt(x)}"])
        assert_refused_at_start(proc, name)
    for x in inside:
        proc = processes.start(f"{binary}_in", [release_binary(binary), *sub, "--ros-args", "-r", "__ns:=/pd_in",
                                                "-p", f"{name}:={fmt(x)}"], ready=ready, ready_timeout=20.0)
        proc.stop()


def test_describe_all_names_at_once(node, ros, repo_root):
    """Every name in one describe_parameters request: a reply of several KB, sent
    as DATA_FRAG (needs rustdds patch 0001, issue 9 defect 1)."""
    _, fqn = node
    names = names_of(ros, fqn, repo_root)
    r = ros.call_service(DescribeParameters, f"{fqn}/describe_parameters",
                         DescribeParameters.Request(names=names), timeout=5.0)
    assert [d.name for d in r.descriptors] == names
    assert all(d.read_only and d.description for d in r.descriptors)
