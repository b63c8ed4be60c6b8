"""`ema_twin compliance / sweep / montecarlo / montecarlo-merge / report` at
the command line: the JSON contracts, shard + merge byte-equality with the
unsharded run, refusal of bad input (exit 2, nothing written)."""

import json
from pathlib import Path

MC = ["montecarlo", "30", "--seed", "5", "--holds", "3", "--hold-time", "0.5", "--t-end", "0.2"]


def run(processes, release_binary, name, *args, timeout=120.0):
    p = processes.start(name, [release_binary("ema_twin"), *args])
    code = p.wait(timeout)
    assert code is not None, f"{name} did not finish in {timeout} s\n{p.tail()}"
    return code, p


def test_shards_merge_to_the_unsharded_bytes(processes, release_binary, tmp_path: Path):
    code, whole = run(processes, release_binary, "whole", *MC, "--json")
    assert code == 0, whole.tail()
    files = []
    for k in range(3):
        code, p = run(processes, release_binary, f"shard{k}", *MC, "--shard", f"{k}/3", "--json")
        assert code == 0, p.tail()
        f = tmp_path / f"shard{k}.json"
        f.write_text(p.stdout())
        files.append(f)
    code, merged = run(processes, release_binary, "merge", "montecarlo-merge", files[2], files[0], files[1],
                       "--json")
    assert code == 0, merged.tail()
    assert merged.stdout() == whole.stdout()
    out = json.loads(whole.stdout())
    assert out["shard"] == {"k": 0, "n": 1}
    assert [s["index"] for s in out["transients"]] == list(range(30))
    assert [v["osm"] for v in out["summary"]] == ["none", "default"]
    for v in out["summary"]:
        assert v["detected"] + v["missed"] == 30
        assert v["holds"] == 3
    # The benchmark figure goes to stderr, never into the JSON.
    assert "transients/s" in whole.stderr()

    # Missing, overlapping and foreign shards are refused; nothing printed.
    code, p = run(processes, release_binary, "missing", "montecarlo-merge", files[0], files[1], "--json")
    assert code == 2 and p.stdout() == "" and "missing" in p.stderr()
    code, p = run(processes, release_binary, "twice", "montecarlo-merge", files[0], files[0], files[1], files[2])
    assert code == 2 and "twice" in p.stderr()
    code, p = run(processes, release_binary, "other_seed", *MC[:3], "6", *MC[4:], "--shard", "0/3", "--json")
    assert code == 0, p.tail()
    other = tmp_path / "other.json"
    other.write_text(p.stdout())
    code, p = run(processes, release_binary, "foreign", "montecarlo-merge", other, files[1], files[2])
    assert code == 2 and "seed" in p.stderr()


def test_bad_input_is_refused(processes, release_binary, tmp_path: Path):
    png = tmp_path / "never.png"
    cases = [
        (["sweep", "--param", "monitors.osm_limit", "--values", "1", "--plot", png], "osm_limit"),
        (["sweep", "--param", "rd", "--values", "", "--plot", png], "empty"),
        (["sweep", "--param", "rd", "--values", "1,nan", "--plot", png], "not finite"),
        (["montecarlo", "0", "--plot", png], "N"),
        (["montecarlo", "5", "--shard", "3/3", "--plot", png], "shard"),
        (["montecarlo", "5", "--shard", "0/0", "--plot", png], "shard"),
        (["compliance", "--amplitude", "0", "--plot", png], "amplitude"),
    ]
    for i, (args, word) in enumerate(cases):
        code, p = run(processes, release_binary, f"bad{i}", *args)
        assert code == 2, (args, p.tail())
        assert word in p.stderr(), (args, p.stderr())
        assert p.stdout() == ""
    assert not png.exists()


def test_sweep_and_compliance_json(processes, release_binary, tmp_path: Path):
    png = tmp_path / "rd.png"
    code, p = run(processes, release_binary, "sweep", "sweep", "--param", "rd", "--values", "0,30",
                  "--osm-filter", "none", "--json", "--plot", png)
    assert code == 0, p.tail()
    out = json.loads(p.stdout())
    assert out["key"] == "inverter.r_d" and [r["value"] for r in out["rows"]] == ["0", "30"]
    for r in out["rows"]:
        for key in ("t_fd", "t_fc", "first_monitor", "dev_at_fd", "dev_at_fc", "dev_max",
                    "peak_omega_m", "peak_iq", "peak_i"):
            assert key in r, key
    assert png.is_file() and (tmp_path / "rd_figures.png").is_file()

    bode = tmp_path / "bode.png"
    code, p = run(processes, release_binary, "compliance", "compliance", "--points", "8",
                  "--rejection-time", "0.2", "--json", "--plot", bode)
    assert code == 0, p.tail()
    out = json.loads(p.stdout())
    assert [c["ses"] for c in out["curves"]] == [True, False]
    for c in out["curves"]:
        assert 1.0 <= c["resonance_hz"] <= 200.0
        assert c["resonance_mag"] > out["drivetrain_compliance"]
    assert bode.is_file()


def test_report_quick_writes_every_section(processes, release_binary, tmp_path: Path):
    code, p = run(processes, release_binary, "report", "report", "--quick", "--out", tmp_path,
                  timeout=300.0)
    # Every section must be generated: exit 0 and no MISSING marker.
    assert code == 0, p.tail()
    md = (tmp_path / "report.md").read_text()
    assert "MISSING" not in md, [line for line in md.splitlines() if "MISSING" in line]
    for head in ("## 1. Failure transient", "## 2. Nominal holds", "## 3. Step-size convergence",
                 "## 4. Virtual identification", "## 5. Load-disturbance rejection",
                 "## 6. Failure-transient sweeps", "## 7. Monitor robustness", "### 7.1 Sharding check"):
        assert head in md, head
    for line in md.splitlines():
        if line.startswith("![") and "](report/" in line:
            target = line.split("](", 1)[1].split(")", 1)[0]
            assert (tmp_path / target).is_file(), target
