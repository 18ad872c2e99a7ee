"""``primpc campaign report`` on a synthetic campaign folder with known numbers (no simulation)."""

from __future__ import annotations

import json
import pathlib

import pytest
import yaml

from primpc_drake.campaigns.report import build_report, write_report
from primpc_drake.campaigns.runner import CAMPAIGN_FILE, PLAN_FILE, campaign_to_dict
from primpc_drake.campaigns.statistics import fisher_test, format_p, rank_sum_test
from primpc_drake.campaigns.trials import plan_trials
from primpc_drake.config.campaign import campaign_from_mapping

CAMPAIGN = {
    "name": "synthetic",
    "trials": 3,
    "duration_s": 180.0,
    "description": "made up numbers",
    "conditions": [
        {"name": "ours", "label": "Ours", "group": "Ours", "num_samples": 350},
        {"name": "ours_n100", "label": "Ours N=100", "group": "Ours", "num_samples": 100},
        {
            "name": "noprim",
            "label": "No primitive",
            "group": "No primitive",
            "num_samples": 350,
            "task_options": {"action_space": "joint"},
        },
        {"name": "no_constraint", "label": "No constraint", "task_options": {"drop_constraint": False}},
        {"name": "grasp_ours", "label": "Ours", "task": "grasp", "vary_placement": False, "paper": "90% (9/10)"},
        {"name": "grasp_noprim", "label": "No primitive", "task": "grasp", "vary_placement": False},
        {"name": "reorient", "label": "With constraint", "task": "reorientation"},
        {"name": "reorient_free", "label": "Without constraint", "task": "reorientation"},
    ],
    "experiments": [
        {
            "name": "budget",
            "kind": "rotation_budget",
            "reference": "ours",
            "conditions": ["ours_n100", "ours", "noprim"],
        },
        {
            "name": "ablation",
            "kind": "rotation_ablation",
            "reference": "ours",
            "conditions": ["ours", "no_constraint", "noprim"],
            "pooled": ["noprim"],
        },
        {"name": "mismatch", "kind": "model_mismatch", "reference": "ours", "conditions": ["ours", "no_constraint"]},
        {"name": "grasp", "kind": "grasp", "reference": "grasp_ours", "conditions": ["grasp_ours", "grasp_noprim"]},
        {
            "name": "reorientation",
            "kind": "reorientation",
            "reference": "reorient",
            "conditions": ["reorient", "reorient_free"],
        },
    ],
}

# condition -> per trial: task_metrics (None: the trial failed)
ROTATION = {
    "ours": [
        dict(attempts=3, successes=3, turn_speeds_deg_s=[18.0, 19.0, 20.0], drops=0),
        dict(attempts=2, successes=2, turn_speeds_deg_s=[17.0, 21.0], drops=0),
        dict(attempts=2, successes=2, turn_speeds_deg_s=[19.5, 18.5], drops=0),
    ],
    "ours_n100": [dict(attempts=1, successes=0, turn_speeds_deg_s=[], drops=1)] * 3,
    "noprim": [
        dict(attempts=1, successes=0, turn_speeds_deg_s=[], drops=1, max_rotation_per_attempt_deg=[a])
        for a in (130.0, 150.0, 120.0)
    ],
    "no_constraint": [
        dict(attempts=3, successes=2, turn_speeds_deg_s=[20.0, 22.0], drops=1),
        dict(attempts=2, successes=1, turn_speeds_deg_s=[21.0], drops=1),
        None,
    ],
}
GRASP = {"grasp_ours": [True, True, False], "grasp_noprim": [False, False, False]}
REORIENT = {
    "reorient": [(True, 52.0, 7.5), (True, 52.0, 8.0), (False, 30.0, 9.0)],
    "reorient_free": [(False, 20.0, 8.5), (False, 12.0, 8.0), (True, 52.0, 7.0)],
}


def write_synthetic_campaign(out: pathlib.Path) -> None:
    campaign = campaign_from_mapping(CAMPAIGN)
    out.mkdir(parents=True)
    (out / CAMPAIGN_FILE).write_text(yaml.safe_dump(campaign_to_dict(campaign)))
    specs = plan_trials(campaign)
    (out / PLAN_FILE).write_text(json.dumps([s.as_dict() for s in specs]))
    for spec in specs:
        folder = out / spec.folder
        folder.mkdir(parents=True)
        k = spec.index
        if spec.condition in ROTATION:
            task = ROTATION[spec.condition][k]
        elif spec.condition in GRASP:
            task = {"success": GRASP[spec.condition][k]}
        else:
            done, active, rmse = REORIENT[spec.condition][k]
            task = {
                "completed": done,
                "active_duration_s": active,
                "heading_rmse_deg": rmse,
                "hold_error_deg": 1.8,
                "heading_time_s": [0.0, 1.0, 2.0],
                "heading_desired_deg": [0.0, 6.0, 12.0],
                "heading_measured_deg": [0.0, 5.0, 11.0],
            }
        record = {
            **spec.as_dict(),
            "status": "completed" if task is not None else "failed",
            "failure": None
            if task is not None
            else {"kind": "grasp_not_found", "message": "GraspNotFound: object touches the palm"},
            "wall_s": 100.0,
        }
        (folder / "trial.json").write_text(json.dumps(record))
        if task is not None:
            metrics = {
                "status": "completed",
                "simulated_s": spec.duration_s,
                "task_metrics": task,
                "object": {"dropped": bool(task.get("drops", 0)) or task.get("completed") is False},
                "planner": {"mean_compute_wall_s": 0.038 if spec.num_samples == 350 else 0.02},
            }
            (folder / "metrics.json").write_text(json.dumps(metrics))
    # One trial that never finished (no trial.json): shown as pending.
    (out / "grasp_noprim" / "trial_002" / "trial.json").unlink()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "synthetic"
    write_synthetic_campaign(out)
    md, html = write_report(out)
    return out, md.read_text(), html.read_text()


def table_row(markdown: str, section: str, label: str) -> list[str]:
    part = markdown.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] == label:
            return cells
    raise AssertionError(f"no row {label!r} in section {section!r}")


def test_rotation_tables_give_counts_speeds_drops_and_p_values(report):
    _, md, _ = report
    ours = table_row(md, "ablation", "Ours")
    assert ours[2:6] == ["3/3", "100.0% (7/7)", "19.00 (7 turns)", "0"] and ours[-3:] == ["ref", "ref", "ref"]
    free = table_row(md, "ablation", "No constraint")
    assert free[2:6] == ["2/3 (1 failed)", "60.0% (3/5)", "21.00 (3 turns)", "2"]
    assert free[-3] == format_p(rank_sum_test([1.0, 1.0, 1.0], [2 / 3, 0.5]))
    assert free[-2] == format_p(rank_sum_test([19.0, 19.0, 19.0], [21.0, 21.0]))
    assert free[-1] == format_p(rank_sum_test([0, 0, 0], [1, 1]))
    pooled = table_row(md, "ablation", "pooled: No primitive")
    assert pooled[3] == "0.0% (0/3)" and pooled[6] == "133 +- 15"
    assert table_row(md, "budget", "Ours N=100")[1] == "100"
    assert table_row(md, "budget", "Ours")[7] == "38.0"  # mean update time, ms


def test_binary_and_reorientation_tables(report):
    _, md, _ = report
    noprim = table_row(md, "grasp", "No primitive")
    assert noprim[2] == "2/3 (1 pending)" and noprim[3] == "0.0% (0/2)"
    assert noprim[5] == "n/a"  # drops: a grasp's prism starts on the table, no trial reports one
    # A condition's ``paper`` text gets its own last column; rows without one show "-".
    assert noprim[-2] == format_p(fisher_test(2, 3, 0, 2)) and noprim[-1] == "-"
    assert table_row(md, "grasp", "Ours")[-1] == "90% (9/10)"
    assert "paper" not in md.split("## ablation\n", 1)[1].split("\n## ", 1)[0]
    free = table_row(md, "reorientation", "Without constraint")
    assert free[3] == "33.3% (1/3)" and free[4] == "20.0" and free[5] == "8.00"
    assert free[-4] == format_p(fisher_test(2, 3, 1, 3))
    assert free[-3] == format_p(rank_sum_test([52.0, 52.0, 30.0], [20.0, 12.0, 52.0]))


def test_report_names_failures_and_embeds_every_figure(report):
    out, md, html = report
    assert "## Failed and not-run trials" in md and "GraspNotFound: object touches the palm" in md
    for name in ("budget", "ablation", "mismatch", "grasp", "reorientation"):
        figure = out / "report" / "figures" / f"{name}.png"
        assert figure.is_file() and figure.stat().st_size > 5000
        assert f"](figures/{name}.png)" in md
    assert html.startswith("<!DOCTYPE html>") and html.count("data:image/png;base64,") == 5
    assert html.count("<table>") == sum(line.startswith("|---|") for line in md.splitlines())
    assert "<h2>Rotation" not in html and "<h2>ablation</h2>" in html


def test_report_of_a_folder_that_is_not_a_campaign_says_so(tmp_path):
    with pytest.raises(ValueError, match="not a campaign folder"):
        build_report(tmp_path)


def test_report_with_an_updated_campaign_file_relabels_without_rerunning(report, tmp_path):
    """``primpc campaign report DIR --campaign FILE``: FILE's labels and paper texts, DIR's trials."""
    import copy

    out, _, _ = report
    updated = copy.deepcopy(CAMPAIGN)
    updated["conditions"][0]["label"] = "Ours (relabelled)"
    updated["conditions"][0]["paper"] = "100% (86/86)"
    path = tmp_path / "updated.yaml"
    path.write_text(yaml.safe_dump(updated))
    blocks = build_report(out, path)
    from primpc_drake.campaigns.report import to_markdown

    md = to_markdown(blocks, out / "report")
    row = table_row(md, "ablation", "Ours (relabelled)")
    assert row[2:4] == ["3/3", "100.0% (7/7)"] and row[-1] == "100% (86/86)"
    missing = copy.deepcopy(CAMPAIGN)
    missing["conditions"] = missing["conditions"][1:]
    missing["experiments"] = [e for e in missing["experiments"] if "ours" not in e["conditions"]]
    path.write_text(yaml.safe_dump(missing))
    with pytest.raises(ValueError, match=r"missing \['ours'\]"):
        build_report(out, path)
