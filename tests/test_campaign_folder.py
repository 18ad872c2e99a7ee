"""A campaign folder describes its trial folders once (its own README.md and schema.json,
none per trial), and ``results/`` holds one such folder per shipped campaign file, each
still accepted as that campaign's folder and trials."""

from __future__ import annotations

import json
import pathlib
import shutil

import pytest
import yaml

from primpc_drake.campaigns.runner import (
    CAMPAIGN_FORMAT,
    README_FILE,
    SCHEMA_FILE,
    campaign_readme,
    campaign_schema,
    is_legacy_campaign_folder,
)
from primpc_drake.campaigns.trial_exec import TRIAL_LOG, TRIAL_RECORD, check_trial_folder
from primpc_drake.campaigns.trials import plan_trials
from primpc_drake.config.campaign import campaign_from_mapping
from primpc_drake.config.simulation import LOG_PERIOD_FIELDS, SimulationConfig, log_periods
from primpc_drake.run.run_folder import RUN_FILES, SIGNAL_DESCRIPTIONS

REPO = pathlib.Path(__file__).resolve().parents[1]
RESULTS = REPO / "results"
SHIPPED = sorted(path.stem for path in (REPO / "campaigns").glob("*.yaml"))
TINY = {"name": "tiny", "description": "Two conditions.", "trials": 1, "conditions": [{"name": "ours"}]}


def test_the_campaign_schema_names_every_trial_file_and_signal_and_where_its_period_is_set():
    campaign = campaign_from_mapping(TINY)
    schema = campaign_schema(campaign)
    assert schema["format"] == CAMPAIGN_FORMAT and schema["campaign"] == "tiny"
    assert set(schema["trial_files"]) == {TRIAL_RECORD, TRIAL_LOG, *RUN_FILES}
    assert set(schema["signals"]) == set(SIGNAL_DESCRIPTIONS)
    json.dumps(schema, allow_nan=False)  # plain JSON
    readme = campaign_readme(campaign)
    assert readme.startswith("# Campaign `tiny`\n\nTwo conditions.\n") and "signals.npz" in readme


def test_each_signals_period_field_is_the_one_the_run_logs_it_at():
    config = SimulationConfig()
    periods = log_periods(config)
    assert set(LOG_PERIOD_FIELDS) == set(periods) == set(SIGNAL_DESCRIPTIONS)
    for name, path in LOG_PERIOD_FIELDS.items():
        value = config
        for part in path.split("."):
            value = getattr(value, part)
        assert value == periods[name], name


def test_results_holds_one_folder_per_shipped_campaign_file_described_once():
    folders = sorted(path.name for path in RESULTS.iterdir() if path.is_dir())
    assert set(folders) <= set(SHIPPED), "a results folder without its campaigns/<name>.yaml"
    for name in folders:
        folder = RESULTS / name
        assert is_legacy_campaign_folder(folder, name), name
        schema = json.loads((folder / SCHEMA_FILE).read_text())
        assert schema["campaign"] == name and (folder / README_FILE).read_text().startswith(f"# Campaign `{name}`")
        copies = [
            str(p.relative_to(RESULTS)) for p in folder.glob("*/trial_*/*") if p.name in (README_FILE, SCHEMA_FILE)
        ]
        assert copies == [], f"trial folders with their own description: {copies[:3]}"


def test_a_committed_trial_folder_without_its_own_description_is_still_its_campaigns_trial(tmp_path):
    folder = RESULTS / "quick"
    campaign = campaign_from_mapping(yaml.safe_load((folder / "campaign.yaml").read_text()))
    spec = next(s for s in plan_trials(campaign) if (folder / s.folder / TRIAL_RECORD).is_file())
    copy = tmp_path / spec.folder
    shutil.copytree(folder / spec.folder, copy)
    assert not (copy / README_FILE).exists() and not (copy / SCHEMA_FILE).exists()
    check_trial_folder(copy, spec)  # accepted: it may be resumed into
    (copy / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="notes.txt"):
        check_trial_folder(copy, spec)
