"""Reports say what really ran: sensing, whether a VLM answered, which parts are oracles."""

from __future__ import annotations

import dataclasses
import json

from optisight.evaluation.suite_runner import RESULTS_FILE
from optisight.reports.provenance import provenance, sensor_profile
from optisight.reports.report import write_report


def test_oracle_parts_are_named(record_factory) -> None:
    rec = record_factory()  # oracle-path agent with the sim-semantic grounder, heuristic reasoner
    prov = provenance([rec])
    assert prov.used_vlm is False
    assert prov.sensors == ("ideal",)
    assert prov.oracle_parts == (
        "grounder sim-semantic (ground-truth masks)",
        "agent oracle-path (plans on the oracle map)",
    )
    line = prov.line()
    assert line.startswith(
        "this run: agent oracle-path, no VLM (reasoner heuristic), ideal sensing, MuJoCo"
    )
    assert line.endswith(
        "ORACLE parts: grounder sim-semantic (ground-truth masks), "
        "agent oracle-path (plans on the oracle map)"
    )


def test_weight_free_vlm_and_realistic_runs(record_factory) -> None:
    plain = dataclasses.replace(
        record_factory(), agent="optisight", grounder="depth-geometry", grounder_is_oracle=False
    )
    assert provenance([plain]).oracle_parts == ()
    assert provenance([plain]).line().endswith("ORACLE parts: none")
    assert provenance([plain]).line().startswith("this run: no VLM")  # the FSM is not named
    baseline = dataclasses.replace(plain, agent="random-doorway")
    assert provenance([baseline]).line().startswith("this run: agent random-doorway, no VLM")
    vlm = dataclasses.replace(
        plain,
        reasoner="openai",
        used_vlm=True,
        config={"sim": "habitat", "sim_config": {"sensors": {"profile": "realistic"}}},
    )
    prov = provenance([plain, vlm])
    assert prov.used_vlm and prov.reasoners == ("heuristic", "openai")
    assert prov.sensors == ("ideal", "realistic") and prov.simulator == ("habitat", "mujoco")
    assert "a VLM (reasoner heuristic/openai), ideal/realistic sensing, Habitat/MuJoCo" in (
        prov.line()
    )
    oracle = dataclasses.replace(plain, reasoner="oracle")
    assert "reasoner oracle (answers from ground truth)" in provenance([oracle]).line()


def test_sensor_profile_reads_every_config_shape() -> None:
    assert sensor_profile({}) == "ideal"
    assert sensor_profile({"sim_config": {"sensors": "realistic"}}) == "realistic"
    assert sensor_profile({"sim_config": {"sensors": {"depth_noise": 1}}}) == "custom"


def test_report_header_summary_and_paper_comparison_state_it(tmp_path, record_factory) -> None:
    recs = [record_factory(seed=0), record_factory(seed=1)]
    (tmp_path / RESULTS_FILE).write_text("".join(r.to_json() + "\n" for r in recs))
    write_report(tmp_path, compare_paper=True, figures=False)
    md = (tmp_path / "report.md").read_text()
    line = provenance(recs).line()
    assert f"**What ran**: {line}." in md
    assert f"Configurations compared: {line}; paper: Qwen3.5-2B" in md
    assert "the paper states none" in md  # the success margin is ours, not the paper's
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["provenance"]["line"] == line
    assert saved["provenance"]["used_vlm"] is False
    assert "| **Reasoner Requests** |" in md


def test_the_oracle_reasoner_is_listed_from_its_class_flag(record_factory) -> None:
    base = dataclasses.replace(
        record_factory(), agent="optisight", grounder="depth-geometry", grounder_is_oracle=False
    )
    prov = provenance([dataclasses.replace(base, reasoner="oracle")])
    assert prov.oracle_parts == ("reasoner oracle (answers from ground truth)",)
    assert provenance([dataclasses.replace(base, reasoner="random")]).oracle_parts == ()
