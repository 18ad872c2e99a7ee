"""Bad-input catalogue, run and campaign folder ownership: an ``--out`` that is not ours
(or ours of another kind) is refused, and ``campaign report`` refuses damaged, edited or
foreign campaign folders with one line naming the file; through the real entry point."""

from __future__ import annotations

import json

import pytest
import yaml
from test_bad_inputs import FILES, assert_clean_failure, bad, bad_files, campaign, run_bad, tree  # noqa: F401

from primpc_drake.core.folders import MARKER_FILE, write_marker

# The campaign the main catalogue's fixture writes as {d}/campaign.yaml.
CAMPAIGN_TEXT = campaign([{"name": "a"}])


def _plan(text: str = CAMPAIGN_TEXT) -> list[dict]:
    from primpc_drake.campaigns.trials import plan_trials
    from primpc_drake.config.campaign import campaign_from_text

    return [s.as_dict() for s in plan_trials(campaign_from_text(text, "campaign"))]


def _campaign_folder(root, name, marker=True, text=CAMPAIGN_TEXT, plan=None):
    folder = root / name
    folder.mkdir()
    (folder / "campaign.yaml").write_text(text)
    (folder / "plan.json").write_text(plan if isinstance(plan, str) else json.dumps(_plan() if plan is None else plan))
    if marker:
        write_marker(folder, "campaign", campaign=yaml.safe_load(CAMPAIGN_TEXT)["name"])
    return folder


@pytest.fixture
def ownership_files(bad_files):  # noqa: F811 -- the imported fixture
    d = bad_files
    user = d / "user_folder"  # a folder of the user's, as `primpc sim --config config.yaml --out .` finds it
    user.mkdir()
    (user / "README.md").write_text("# my notes\n")
    (user / "config.yaml").write_text("seed: 3\n")
    run = d / "run_folder"
    run.mkdir()
    (run / "config.yaml").write_text("seed: 1\n")
    write_marker(run, "run")
    notes = d / "run_with_notes"
    notes.mkdir()
    (notes / "metrics.json").write_text("{}")
    (notes / "notes.txt").write_text("mine\n")
    write_marker(notes, "run")
    trial = d / "trial_folder"
    trial.mkdir()
    (trial / "trial.json").write_text("{}")
    write_marker(trial, "trial", campaign="bad", condition="a", index=0)
    damaged = d / "damaged_marker"
    damaged.mkdir()
    (damaged / MARKER_FILE).write_text('{"format": "primpc-fol')
    only = d / "only_campaign"
    only.mkdir()
    (only / "campaign.yaml").write_text(CAMPAIGN_TEXT)
    _campaign_folder(d, "camp")
    other = _campaign_folder(d, "camp_other", marker=False)
    write_marker(other, "campaign", campaign="zz")
    _campaign_folder(d, "legacy_other", marker=False, text=CAMPAIGN_TEXT.replace("name: bad", "name: zz"))
    _campaign_folder(d, "camp_copied_in", text=CAMPAIGN_TEXT.replace("name: bad", "name: zz"))
    _campaign_folder(d, "plan_truncated", plan=json.dumps(_plan())[:40])
    _campaign_folder(d, "plan_types", plan='[{"condition": 1, "index": "0"}]')
    _campaign_folder(d, "plan_nan", plan=json.dumps(_plan()).replace('"index": 0', '"index": NaN'))
    _campaign_folder(d, "plan_empty", plan="[]")
    _campaign_folder(d, "plan_object", plan='{"a": 1}')
    _campaign_folder(d, "plan_twice", plan=json.dumps(_plan() * 2))
    _campaign_folder(d, "plan_other_campaign", plan=json.dumps([{**s, "campaign": "zz"} for s in _plan()]))
    _campaign_folder(d, "plan_seed_edited", plan=json.dumps([{**s, "seed": 99} for s in _plan()]))
    _campaign_folder(d, "plan_bool_index", plan=json.dumps([{**s, "index": False} for s in _plan()]))
    empty_yaml = _campaign_folder(d, "campaign_yaml_empty")
    (empty_yaml / "campaign.yaml").write_text("")
    garbage = _campaign_folder(d, "campaign_yaml_garbage")
    (garbage / "campaign.yaml").write_text("name: [unclosed\n")
    damaged_camp = _campaign_folder(d, "campaign_marker_damaged")
    (damaged_camp / MARKER_FILE).write_text("[]")
    return d


CATALOGUE_OWNERSHIP = [
    # -- primpc sim --out: a folder that is not ours, or ours of another kind ------------------
    bad("own-sim-out-user-files", "sim hold --seconds 0.01 --out {d}", "--out", "holds other", "a_file"),
    bad(
        "own-sim-out-user-config",
        "sim hold --seconds 0.01 --config {d}/user_folder/config.yaml --out {d}/user_folder",
        "--out",
        "user_folder",
        "holds other",
    ),
    bad("own-sim-out-campaign", "sim hold --seconds 0.01 --out {d}/camp", "--out", "is a campaign folder"),
    bad("own-sim-out-legacy-campaign", "sim hold --seconds 0.01 --out {d}/legacy_other", "--out", "plan.json"),
    bad("own-sim-out-trial", "sim hold --seconds 0.01 --out {d}/trial_folder", "--out", "trial folder"),
    bad("own-sim-out-run-with-notes", "sim hold --seconds 0.01 --out {d}/run_with_notes", "--out", "notes.txt"),
    bad("own-sim-out-damaged-marker", "sim hold --seconds 0.01 --out {d}/damaged_marker", MARKER_FILE, "remove it"),
    # -- primpc campaign run --out --------------------------------------------------------
    bad("own-campaign-out-run", "campaign run {d}/campaign.yaml --out {d}/run_folder --dry-run", "is a run folder"),
    bad("own-campaign-out-trial", "campaign run {d}/campaign.yaml --out {d}/trial_folder", "--out", "trial folder"),
    bad("own-campaign-out-cwd", "campaign run {d}/campaign.yaml --out {d} --dry-run", "--out", "holds other"),
    bad(
        "own-campaign-out-own-input",
        "campaign run {d}/only_campaign/campaign.yaml --out {d}/only_campaign",
        "--out",
        "holds other",
        "campaign.yaml",
    ),
    bad("own-campaign-out-other-campaign", "campaign run {d}/campaign.yaml --out {d}/camp_other", "'zz'", "'bad'"),
    bad("own-campaign-out-legacy-other", "campaign run {d}/campaign.yaml --out {d}/legacy_other", "holds other"),
    bad("own-campaign-out-user-files", "campaign run {d}/campaign.yaml --out {d}/user_folder", "README.md"),
    bad("own-campaign-out-damaged-marker", "campaign run {d}/campaign.yaml --out {d}/damaged_marker", MARKER_FILE),
    # -- primpc campaign report: damaged, edited or foreign campaign folders --------------
    bad("own-report-run-folder", "campaign report {d}/run_folder", "run_folder", "is a run folder"),
    bad("own-report-trial-folder", "campaign report {d}/trial_folder", "trial folder", "not a campaign folder"),
    bad("own-report-a-file", "campaign report {d}/a_file", "a_file", "not a folder"),
    bad("own-report-copied-in", "campaign report {d}/camp_copied_in", "campaign.yaml", "'zz'", "copied in"),
    bad("own-report-plan-truncated", "campaign report {d}/plan_truncated", "plan.json", "not JSON"),
    bad("own-report-plan-types", "campaign report {d}/plan_types", "plan.json", "list of trials"),
    bad("own-report-plan-nan", "campaign report {d}/plan_nan", "plan.json"),
    bad("own-report-plan-empty", "campaign report {d}/plan_empty", "plan.json", "missing"),
    bad("own-report-plan-object", "campaign report {d}/plan_object", "plan.json", "list of trials"),
    bad("own-report-plan-twice", "campaign report {d}/plan_twice", "plan.json", "trials of"),
    bad("own-report-plan-other-campaign", "campaign report {d}/plan_other_campaign", "plan.json", "'zz'"),
    bad("own-report-plan-seed-edited", "campaign report {d}/plan_seed_edited", "plan.json", "seed", "99"),
    bad("own-report-plan-bool-index", "campaign report {d}/plan_bool_index", "plan.json"),
    bad("own-report-campaign-empty", "campaign report {d}/campaign_yaml_empty", "campaign.yaml"),
    bad("own-report-campaign-garbage", "campaign report {d}/campaign_yaml_garbage", "campaign.yaml"),
    bad("own-report-marker-damaged", "campaign report {d}/campaign_marker_damaged", MARKER_FILE),
]


@pytest.mark.parametrize("case", CATALOGUE_OWNERSHIP, ids=lambda c: c.id)
def test_bad_input_fails_cleanly_and_leaves_nothing(case, ownership_files, capsys):
    argv = [a.replace("{d}", str(ownership_files)) for a in case.argv]
    before = tree(ownership_files)
    code, out, err = run_bad(argv, capsys)
    assert_clean_failure(code, out, err, [w.replace("{d}", str(ownership_files)) for w in case.says])
    assert tree(ownership_files) == before, "the failed command created or changed files"


def test_the_ownership_catalogue_has_unique_ids():
    assert len({c.id for c in CATALOGUE_OWNERSHIP}) == len(CATALOGUE_OWNERSHIP) >= 30
