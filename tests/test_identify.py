"""`ema_twin identify` end to end: the JSON contract, the bag path (write the
virtual campaign as bags, identify from them, same parameters; the paper's
tests 1-5 alone without our test 6) and the refusal of a bag without the
needed topics."""

import json
import shutil
from pathlib import Path

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

NAMES = ["L", "R", "lambda_m", "J_m", "T_sfm", "omega_sfm", "d_vfm", "J_o", "T_sfo",
         "omega_sfo", "d_vfo", "k_b", "d_b", "T_hd1", "T_hd2", "T_hd3"]


def run(processes, release_binary, name, *args, timeout=120.0):
    p = processes.start(name, [release_binary("ema_twin"), "identify", *args])
    code = p.wait(timeout)
    assert code is not None, f"identify did not finish in {timeout} s\n{p.tail()}"
    return code, p


def parameters(p):
    out = json.loads(p.stdout())
    return out, {x["name"]: x for x in out["parameters"]}


def test_json_contract_and_bag_round_trip(processes, release_binary, tmp_path: Path):
    bags = tmp_path / "bags"
    code, p = run(processes, release_binary, "virtual", "--json", "--write-bag", bags)
    assert code == 0, p.tail()
    out, direct = parameters(p)
    assert [x["name"] for x in out["parameters"]] == NAMES
    for x in out["parameters"]:
        assert set(x) == {"name", "true", "identified", "rel_error", "test"}
        # The bound with ideal sensors.
        assert abs(x["rel_error"]) <= 0.02, x
        assert x["test"] in (1, 3, 4, 5, 6), x
    assert {direct[n]["test"] for n in ("T_sfo", "omega_sfo", "d_vfo")} == {6}
    assert out["notes"] == []
    runs = sorted(d.name for d in bags.iterdir())
    assert runs == ["test1-a", "test1-b", "test2-a", "test2-b", "test3", "test4", "test5",
                    "test6-a", "test6-b"]

    code, p = run(processes, release_binary, "from_bags", "--json", "--bag", bags)
    assert code == 0, p.tail()
    out, from_bag = parameters(p)
    assert out["sensors"] == "recorded"
    for name in NAMES:
        a, b = direct[name], from_bag[name]
        assert b["test"] == a["test"], name
        assert b["identified"] == pytest.approx(a["identified"], rel=1e-9), name

    # One run alone: only its parameters are identified, the rest keep the configured values.
    code, p = run(processes, release_binary, "one_bag", "--json", "--bag", bags / "test3")
    assert code == 0, p.tail()
    _, one = parameters(p)
    assert one["lambda_m"]["test"] == 3
    assert one["lambda_m"]["identified"] == pytest.approx(direct["lambda_m"]["identified"], rel=1e-12)
    assert one["R"]["test"] is None and one["R"]["identified"] == one["R"]["true"]

    # The paper's five tests alone (test 6 is optional): every parameter is
    # still identified, the output friction from test 5, and the output says so.
    paper = tmp_path / "paper"
    for r in runs[:7]:
        shutil.copytree(bags / r, paper / r)
    code, p = run(processes, release_binary, "paper_bags", "--json", "--bag", paper)
    assert code == 0, p.tail()
    out, five = parameters(p)
    assert all(x["test"] in (1, 3, 4, 5) for x in out["parameters"]), out["parameters"]
    assert {five[n]["test"] for n in ("T_sfo", "omega_sfo", "d_vfo")} == {5}
    assert len(out["notes"]) == 1 and "no test-6 data" in out["notes"][0], out["notes"]
    code, p = run(processes, release_binary, "paper_bags_table", "--bag", paper)
    assert code == 0, p.tail()
    assert "note: no test-6 data" in p.stdout(), p.stdout()


def test_bag_without_the_topics_is_refused(processes, release_binary, tmp_path: Path):
    store = get_typestore(Stores.ROS2_JAZZY)
    Float64 = store.types["std_msgs/msg/Float64"]
    bag = tmp_path / "other"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/ema/flap_cmd", Float64.__msgtype__, typestore=store)
        w.write(conn, 1, store.serialize_cdr(Float64(data=0.1), Float64.__msgtype__))
    code, p = run(processes, release_binary, "refused", "--bag", bag, "--test", "4")
    assert code == 2, p.tail()
    err = p.stderr()
    assert "/joint_states" in err and "/ema/currents" in err, err
    assert p.stdout() == ""


def test_bad_options_are_refused(processes, release_binary, tmp_path: Path):
    code, p = run(processes, release_binary, "sensors_with_bag", "--bag", tmp_path, "--sensors", "table1")
    assert code == 2 and "--sensors" in p.stderr(), p.tail()
    code, p = run(processes, release_binary, "missing", "--bag", tmp_path / "nope")
    assert code == 2 and "does not exist" in p.stderr(), p.tail()


def test_sensor_profile_override_is_honoured_or_refused(processes, release_binary):
    # -p sensors.profile is honoured without --sensors (it used to be overwritten by ideal).
    code, p = run(processes, release_binary, "profile_override", "--json", "-p", "sensors.profile=quantised")
    assert code == 0, p.tail()
    out, rows = parameters(p)
    assert out["sensors"] == "quantised"
    # Quantisation alone: the output inertia within 2 % (the old estimator gave -79 %).
    assert abs(rows["J_o"]["rel_error"]) <= 0.02, rows["J_o"]
    # A conflict with --sensors is refused before anything runs.
    code, p = run(processes, release_binary, "conflict", "--sensors", "table1", "-p", "sensors.profile=quantised")
    assert code == 2, p.tail()
    assert "conflicts" in p.stderr() and "sensors.profile" in p.stderr(), p.stderr()
    assert p.stdout() == ""
    # A sensor error the chosen profile ignores is refused, not dropped.
    code, p = run(processes, release_binary, "ignored", "--sensors", "ideal", "-p", "sensors.current.bias=0.05")
    assert code == 2 and "sensors.current.bias" in p.stderr(), p.tail()


def test_seeds_print_the_spread(processes, release_binary):
    code, p = run(processes, release_binary, "seeds", "--json", "--sensors", "table1", "--seeds", "3,3", timeout=240.0)
    assert code == 0, p.tail()
    out = json.loads(p.stdout())
    assert out["sensors"] == "table1" and out["seeds"] == [3]
    assert [x["name"] for x in out["spread"]] == NAMES
    (seed,) = out["per_seed"]
    assert seed["seed"] == 3 and [x["name"] for x in seed["parameters"]] == NAMES
    for s, x in zip(out["spread"], seed["parameters"]):
        # One seed: the spread is that seed's value.
        assert s["mean"] == pytest.approx(x["identified"], rel=1e-12)
        assert s["min_rel_error"] == s["max_rel_error"] == pytest.approx(x["rel_error"], rel=1e-12)
    assert seed["within_band"] == sum(abs(x["rel_error"]) <= 0.10 for x in seed["parameters"])
    code, p = run(processes, release_binary, "bad_seeds", "--seeds", "5-2")
    assert code == 2 and "--seeds" in p.stderr(), p.tail()
