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


def table_row(md: str, first_cell: str) -> list[str]:
    """The cells of the markdown table row whose first cell is `first_cell`."""
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no row {first_cell!r} in the report")


def paragraph(md: str, start: str) -> str:
    """The paragraph of the report that begins with `start`."""
    for block in md.split("\n\n"):
        if block.startswith(start):
            return block
    raise AssertionError(f"no paragraph starting {start!r}")


def model_json(processes, release_binary, name, *args):
    code, p = run(processes, release_binary, name, *args, "--json")
    assert code == 0, p.tail()
    return json.loads(p.stdout())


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

    check_report_figures(processes, release_binary, md)


def check_report_figures(processes, release_binary, md: str):
    """The quick report's tables and prose carry the figures the model's own
    commands print when run on their own (formatted as the report formats
    them), and its prose has no missing figure."""
    ms = lambda x: f"{x * 1e3:.2f}"  # noqa: E731
    default = model_json(processes, release_binary, "t_default", "transient")
    literal = model_json(processes, release_binary, "t_literal", "transient", "--osm-filter", "none")
    for first, fig in (("(defaults)", default), ("`--osm-filter none`", literal)):
        row = table_row(md, first)
        assert row[1:7] == [ms(fig["t_fd"]), fig["first_monitor"], ms(fig["dev_at_fd"]),
                            ms(fig["dev_at_fc"]), ms(fig["dev_max"]), f"{fig['peak_omega_m']:.1f}"], row
    text = paragraph(md, "**Assumptions.** The scenario is the worst case")
    for what, fig in (("the literal monitors, `--osm-filter none`,", literal), ("the default set,", default)):
        want = f"{what} `t_FD` {ms(fig['t_fd'])} ms (first `{fig['first_monitor']}`), {ms(fig['dev_max'])} mrad"
        assert want in text, (want, text)

    hold = model_json(processes, release_binary, "hold_literal", "hold", "--loads", "table2",
                      "-p", "monitors.osm_filter=none")
    row = table_row(md, "`ema_twin hold --loads table2 -p monitors.osm_filter=none`")
    assert row[3] == f"{hold['pos_err_max'] * 1e3:.3f}" and row[4] == f"{hold['osm_value_max']:.4f}", row
    assert hold["confirmed"], "the literal OSM false-alarms in the Table 2 hold (model-spec.md §6.1)"
    text = paragraph(md, "**Assumptions.** The random part of the load")
    want = f"the literal OSM (`osm_filter=none`) confirms `{'`, `'.join(hold['confirmed'])}` " \
           f"(first at {hold['t_fd']:.4f} s)"
    assert want in text, (want, text)

    stab = model_json(processes, release_binary, "stability", "stability")
    cl, ses = stab["current_loop"], stab["ses"]
    text = paragraph(md, "**What SES does**")
    for want in (f"its poles are at {cl['natural_hz']:.1f} Hz with ζ {cl['damping']:.3f}",
                 f"gain {cl['gain']:.2f} and phase {cl['phase_deg']:.1f}°",
                 f"reaches the motor at {ses['phase_with_current_loop_deg']:.1f}°",
                 f"adds {ses['stiffness_at_centre']:.1f} N·m/rad at its {ses['centre_hz']:.1f} Hz centre"):
        assert want in text, (want, text)
    # Every figure the prose quotes was computed: none is missing.
    for start in ("**Assumptions.** The scenario", "**Assumptions.** The random part", "**What SES does**",
                  "* `t_FD` and the deviations"):
        assert "—" not in paragraph(md, start), start
