"""``primpc campaign report DIR``: Markdown + HTML report of a campaign folder.

Reads ``campaign.yaml``, ``plan.json`` and every trial's ``trial.json`` / ``metrics.json``
(so a report can be written at any time, also mid-campaign: unfinished trials show as
pending), and writes ``DIR/report/report.md``, ``report.html`` (figures embedded, one
file to send) and ``figures/*.png``. One section per experiment: a table (success ratio
with counts, median successful-turn speed, drops, mean update time, p-values of the
trial-level tests vs the reference) and a figure; then failures, named per condition.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import pathlib
from collections.abc import Callable, Sequence

import numpy as np

from primpc_drake.campaigns import figures
from primpc_drake.campaigns.aggregate import (
    TESTS_BY_KIND,
    ConditionSummary,
    compare,
    number_text,
    ratio_text,
    summarize,
)
from primpc_drake.campaigns.outcomes import GRASP_HELD_S, TrialRow, heading_trace, load_trial_rows
from primpc_drake.campaigns.runner import CAMPAIGN_FILE, PLAN_FILE
from primpc_drake.campaigns.statistics import format_p
from primpc_drake.config.campaign import CampaignConfig, ConditionConfig, ExperimentConfig, campaign_from_text
from primpc_drake.core.folders import KIND_TEXT, MARKER_FILE, read_marker
from primpc_drake.core.paths import read_text_file

ROTATION_KINDS = ("rotation_budget", "rotation_ablation", "object_size", "model_mismatch")
# Table layout for conditions that no experiment lists (binary-outcome layout otherwise).
_TASK_KIND = {"rotation": "rotation_ablation", "reorientation": "reorientation"}


@dataclasses.dataclass(frozen=True)
class Table:
    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


# A report is a list of blocks: ("h1" | "h2" | "p", text), Table, or ("img", path, alt).
Block = tuple | Table


def _placement_text(campaign) -> str:
    varied = [c for c in campaign.conditions if c.vary_placement]
    if not varied or campaign.placement_radius_m <= 0:
        return "Every trial starts from the same placement. "
    where = "" if len(varied) == len(campaign.conditions) else f" ({len(varied)} of the conditions)"
    return f"Placements vary within a {2e2 * campaign.placement_radius_m:.1f} cm disc{where}. "


def _plan_error(plan_path: pathlib.Path, message: str) -> ValueError:
    return ValueError(f"trial plan {plan_path} {message}; rerun 'primpc campaign run' on the folder's campaign")


def _read_plan(plan_path: pathlib.Path, campaign: CampaignConfig, campaign_path: pathlib.Path) -> list[dict]:
    """``plan.json``, checked against the trials planned from ``campaign.yaml``: the same
    campaign, conditions, trial indices, seeds, tasks, budgets and durations (the config
    hashes are the plan's: what ran, with the code of the day)."""
    from primpc_drake.campaigns.trials import plan_trials

    expected = {(s.condition, s.index): s.as_dict() for s in plan_trials(campaign)}
    if not plan_path.is_file():
        return list(expected.values())
    try:
        plan = json.loads(read_text_file(plan_path, "trial plan"))
    except json.JSONDecodeError as exc:
        raise _plan_error(plan_path, f"is not JSON ({exc})") from None
    if not isinstance(plan, list) or not all(
        isinstance(s, dict)
        and isinstance(s.get("condition"), str)
        and isinstance(s.get("index"), int)
        and not isinstance(s.get("index"), bool)
        and isinstance(s.get("config_hash"), str)
        for s in plan
    ):
        raise _plan_error(plan_path, "is not a list of trials (condition, index, config_hash)")
    names = {s.get("campaign") for s in plan} - {None}
    if names and names != {campaign.name}:
        raise _plan_error(
            plan_path,
            f"is of campaign {sorted(names)[0]!r}, but {campaign_path} is campaign {campaign.name!r} "
            "(another campaign's file copied in?)",
        )
    given = {(s["condition"], s["index"]): s for s in plan}
    if len(given) != len(plan) or set(given) != set(expected):
        missing, extra = sorted(set(expected) - set(given)), sorted(set(given) - set(expected))
        raise _plan_error(
            plan_path,
            f"does not hold the trials of {campaign_path} (missing {missing[:3]}, not planned {extra[:3]})",
        )
    for key, spec in expected.items():
        for field in ("seed", "task", "num_samples", "duration_s"):
            if field in given[key] and given[key][field] != spec[field]:
                raise _plan_error(
                    plan_path,
                    f"gives {key[0]} trial {key[1]} {field} {given[key][field]!r}, but {campaign_path} plans "
                    f"{spec[field]!r} (another campaign's file copied in?)",
                )
    return [{**expected[(s["condition"], s["index"])], "config_hash": s["config_hash"]} for s in plan]


def load_campaign_folder(
    out_dir: str | pathlib.Path,
    campaign_file: str | pathlib.Path | None = None,
) -> tuple[CampaignConfig, list[dict], list[TrialRow]]:
    """The campaign, its trial plan and a row per planned trial, from a campaign folder,
    checked: its marker (when it has one, ``core.folders``) of this campaign, ``plan.json``
    that of its ``campaign.yaml``, and each trial folder that trial (``outcomes.
    load_trial_rows``: others are ``skipped``, saying why). One-line errors name the file.

    ``campaign_file``: report with this campaign YAML's labels, ``paper`` texts and
    experiments instead of the folder's copy (the trials stay the folder's); it must
    declare exactly the folder's conditions.
    """
    out = pathlib.Path(out_dir)
    if not out.is_dir():
        raise ValueError(f"campaign folder {out} {'does not exist' if not out.exists() else 'is not a folder'}")
    path = out / CAMPAIGN_FILE
    marker = read_marker(out)
    if marker is not None and marker["kind"] != "campaign":
        raise ValueError(f"{out} is {KIND_TEXT[marker['kind']]} ({MARKER_FILE}), not a campaign folder")
    if not path.is_file():
        raise ValueError(f"{out} is not a campaign folder: no {CAMPAIGN_FILE} (made by 'primpc campaign run')")
    campaign = campaign_from_text(read_text_file(path, "campaign file"), str(path))
    if marker is not None and marker.get("campaign") != campaign.name:
        raise ValueError(
            f"campaign file {path} is campaign {campaign.name!r}, but {out} is the folder of campaign "
            f"{marker.get('campaign')!r} ({MARKER_FILE}; another campaign's file copied in?)"
        )
    plan = _read_plan(out / PLAN_FILE, campaign, path)
    rows = load_trial_rows(out, plan, campaign.name)
    if campaign_file is not None:
        from primpc_drake.config.campaign import load_campaign

        override = load_campaign(campaign_file)
        ran = {c.name for c in campaign.conditions}
        given = {c.name for c in override.conditions}
        if ran != given:
            raise ValueError(
                f"{campaign_file} does not declare the conditions of {out}: missing "
                f"{sorted(ran - given)}, not run {sorted(given - ran)}"
            )
        campaign = override
    return campaign, plan, rows


def skipped_trials(rows: Sequence[TrialRow]) -> list[tuple[str, list[str]]]:
    """(reason, trial folders) of every trial folder that was not counted, by reason."""
    by_reason: dict[str, list[str]] = {}
    for row in rows:
        if row.status == "skipped":
            by_reason.setdefault(row.failure or "not this campaign's trial", []).append(
                f"{row.condition}/trial_{row.index:03d}"
            )
    return list(by_reason.items())


def _n_of(campaign: CampaignConfig, condition: ConditionConfig) -> int:
    return condition.num_samples or campaign.base.controller.planner.num_samples


def _trials_text(s: ConditionSummary) -> str:
    text = f"{s.completed}/{s.trials}"
    counts = (("failed", s.failed), ("not run", s.not_run), ("pending", s.pending), ("skipped", s.skipped))
    extra = [f"{v} {k}" for k, v in counts if v]
    return text + (f" ({', '.join(extra)})" if extra else "")


def _speed_text(s: ConditionSummary) -> str:
    if not s.turn_speeds_deg_s:
        return "n/a (0 turns)"
    return f"{s.median_turn_speed_deg_s:.2f} ({len(s.turn_speeds_deg_s)} turns)"


def _update_text(s: ConditionSummary) -> str:
    return number_text(None if s.mean_update_s is None else 1e3 * s.mean_update_s, 1)


def _drops_text(s: ConditionSummary) -> str:
    """Total drops, or n/a when no trial reports any (grasping: the prism starts on the table)."""
    return str(s.drops) if s.trial_drops else "n/a"


def _count_text(count: tuple[int, int]) -> str:
    return ratio_text(*count)


def _median_text(values: Sequence[float], digits: int = 1) -> str:
    return number_text(float(np.median(values)) if values else None, digits)


def _mean_sd_text(values: Sequence[float]) -> str:
    if not values:
        return "n/a"
    sd = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return f"{np.mean(values):.0f} +- {sd:.0f}"


def _experiment_table(kind: str, campaign: CampaignConfig, entries, p_values) -> Table:
    """Rows of one experiment; ``p_values[name]`` maps outcome -> TestResult (or {})."""
    tests = TESTS_BY_KIND[kind]
    p_headers = tuple(f"p {label}" for _, label, _ in tests)
    if kind in ROTATION_KINDS:
        headers = (
            "condition",
            "N",
            "trials",
            "success ratio",
            "median turn speed [deg/s]",
            "drops",
            "max rotation / attempt [deg]",
            "mean update [ms]",
        ) + p_headers
    elif kind == "reorientation":
        headers = (
            "condition",
            "N",
            "trials",
            "completed",
            "median active duration [s]",
            "median heading RMSE [deg]",
            "median hold error [deg]",
            "drops",
        ) + p_headers
    else:
        held = (f"held >= {GRASP_HELD_S:g} s",) if kind == "grasp" else ("held to the end", "grasped")
        arm = ("arm over its speed limit",) if kind == "arm_hand" else ()
        headers = ("condition", "N", "trials", "success", *held, "drops", *arm, "mean update [ms]") + p_headers
    rows = []
    for condition, s in entries:
        n = str(_n_of(campaign, condition)) if condition is not None else "-"
        label = condition.display if condition is not None else s.label
        if kind in ROTATION_KINDS:
            attempt_text = _mean_sd_text(s.max_rotation_per_attempt_deg)
            cells = (
                label,
                n,
                _trials_text(s),
                ratio_text(s.successes, s.attempts),
                _speed_text(s),
                _drops_text(s),
                attempt_text,
                _update_text(s),
            )
        elif kind == "reorientation":
            cells = (
                label,
                n,
                _trials_text(s),
                _count_text(s.completed_count),
                _median_text(s.active_durations_s),
                number_text(s.median_heading_rmse_deg, 2),
                number_text(s.median_hold_error_deg, 2),
                _drops_text(s),
            )
        else:
            held = (_count_text(s.completed_count),) if kind == "arm_hand" else ()  # held to the end
            arm = (_count_text(s.arm_stopped_count),) if kind == "arm_hand" else ()
            cells = (
                label,
                n,
                _trials_text(s),
                _count_text(s.success_count),
                *held,
                _count_text(s.grasped_count),
                _drops_text(s),
                *arm,
                _update_text(s),
            )
        results = p_values.get(s.name, {})
        is_reference = bool(p_values) and condition is not None and s.name not in p_values
        rows.append(
            cells
            + tuple(format_p(results.get(key)) if results else ("ref" if is_reference else "") for key, _, _ in tests)
        )
    papers = [condition.paper if condition is not None else "" for condition, _ in entries]
    if any(papers):
        headers += ("paper",)
        rows = [row + (paper or "-",) for row, paper in zip(rows, papers)]
    return Table(headers, tuple(rows))


def _trial_rows_of(rows: Sequence[TrialRow], names: Sequence[str]) -> list[TrialRow]:
    wanted = set(names)
    return [r for r in rows if r.condition in wanted]


def _measured_heading(out: pathlib.Path, row: TrialRow) -> dict | None:
    """The heading trace from the logged state: measured twist about the prism axis and,
    when the reorientation task's profile can be rebuilt from the trial's task options,
    the desired heading."""
    from primpc_drake.core.quaternions import unwrapped_heading
    from primpc_drake.run.run_folder import read_signals

    folder = out / row.condition / f"trial_{row.index:03d}"
    try:
        t, state = read_signals(folder)["true_state"]
    except (OSError, KeyError, ValueError):
        return None
    if t.size == 0:
        return None
    heading = unwrapped_heading(state[:, 4:8])  # qpos[3:7], after the mujoco time column
    trace = {
        "heading_time_s": t.tolist(),
        "heading_measured_deg": np.degrees(heading).tolist(),
        "title": f"{row.condition}, trial {row.index} (measured twist)",
    }
    try:  # the task's own profile; any mismatch just leaves the desired curve out
        from primpc_drake.tasks.reorientation import ReorientationOptions
        from primpc_drake.tasks.task_entry import options_into

        options = json.loads((folder / "metrics.json").read_text())["config"]["task_options"]
        profile = options_into(ReorientationOptions, options, "task 'reorientation'").profile
        trace["heading_desired_deg"] = np.degrees(profile.desired_rad(t)).tolist()
        trace["title"] = f"{row.condition}, trial {row.index}"
    except Exception:  # noqa: BLE001,S110 -- optional decoration of the figure
        pass
    return trace


def _figure(
    kind: str,
    experiment: ExperimentConfig,
    campaign: CampaignConfig,
    entries,
    pooled,
    rows,
    out: pathlib.Path,
    path: pathlib.Path,
) -> pathlib.Path:
    if kind == "rotation_budget":
        return figures.budget_figure(entries, path, {c.name: _n_of(campaign, c) for c, _ in entries})
    if kind == "rotation_ablation":
        return figures.ablation_figure(entries, path, pooled)
    if kind == "object_size":
        return figures.object_size_figure(entries, path)
    if kind == "model_mismatch":
        return figures.mismatch_figure(entries, path)
    if kind == "reorientation":
        reference = experiment.reference or experiment.conditions[0]
        candidates = [r for r in rows if r.condition == reference and r.ok]
        trace = None
        for row in candidates:
            trace = heading_trace(out, row)
            if trace:
                trace = {**trace, "title": f"{reference}, trial {row.index}"}
                break
        if trace is None and candidates:
            trace = _measured_heading(out, candidates[0])

        def outcome(row: TrialRow) -> str:
            return "completed" if row.completed else "dropped" if row.drops else "ended"

        durations = [
            [
                (r.active_duration_s, outcome(r))
                for r in rows
                if r.condition == c.name and r.ok and r.active_duration_s is not None
            ]
            for c, _ in entries
        ]
        return figures.reorientation_figure(entries, path, trace, durations)
    return figures.binary_figure(entries, path, experiment.title or experiment.name)


def experiment_blocks(
    campaign: CampaignConfig,
    experiment: ExperimentConfig,
    rows: Sequence[TrialRow],
    out: pathlib.Path,
    figure_dir: pathlib.Path,
) -> list[Block]:
    """Heading, table, figure and notes of one experiment."""
    kind = experiment.kind
    entries = [
        (campaign.condition(name), summarize(name, campaign.condition(name).display, _trial_rows_of(rows, [name])))
        for name in experiment.conditions
    ]
    pooled = None
    if experiment.pooled:
        pooled = summarize(
            "pooled",
            "pooled: " + ", ".join(campaign.condition(n).display for n in experiment.pooled),
            _trial_rows_of(rows, experiment.pooled),
        )
    p_values = {}
    if experiment.reference:
        reference_rows = _trial_rows_of(rows, [experiment.reference])
        for condition, _ in entries:
            if condition.name != experiment.reference:
                p_values[condition.name] = compare(kind, reference_rows, _trial_rows_of(rows, [condition.name]))
        if pooled is not None:
            p_values["pooled"] = compare(kind, reference_rows, _trial_rows_of(rows, experiment.pooled))
    table_entries = entries + ([(None, pooled)] if pooled is not None else [])
    blocks: list[Block] = [("h2", experiment.title or experiment.name)]
    reference = campaign.condition(experiment.reference).display if experiment.reference else None
    tests = ", ".join(
        f"{label} ({'Fisher exact' if test == 'fisher' else 'exact rank-sum'})"
        for _, label, test in TESTS_BY_KIND[kind]
    )
    blocks.append(
        (
            "p",
            f"Kind `{kind}`. "
            + (
                f"p-values: two-sided, trial level, vs **{reference}**: {tests}."
                if reference
                else "No reference condition: no tests."
            ),
        )
    )
    blocks.append(_experiment_table(kind, campaign, table_entries, p_values))
    path = _figure(kind, experiment, campaign, entries, pooled, rows, out, figure_dir / f"{experiment.name}.png")
    blocks.append(("img", path, experiment.title or experiment.name))
    return blocks


def _failure_blocks(campaign: CampaignConfig, rows: Sequence[TrialRow]) -> list[Block]:
    lines = []
    for condition in campaign.conditions:
        s = summarize(condition.name, condition.display, _trial_rows_of(rows, [condition.name]))
        for message, count in s.failures:
            lines.append(
                (f"{condition.name} ({condition.display})" if condition.label else condition.name, str(count), message)
            )
    if not lines:
        return []
    return [
        ("h2", "Failed and not-run trials"),
        (
            "p",
            "A failed trial (no grasp found for its placement) is a result and is not rerun unless "
            "`--retry-failed`; a trial that raised an error or was not run (its task is not registered "
            "yet) runs again at the next `primpc campaign run`.",
        ),
        Table(("condition", "trials", "reason"), tuple(lines)),
    ]


def build_report(
    out_dir: str | pathlib.Path,
    campaign_file: str | pathlib.Path | None = None,
    warn: Callable[[str], None] | None = None,
) -> list[Block]:
    """The report's blocks (figures are written to ``out_dir/report/figures``);
    ``campaign_file`` as in :func:`load_campaign_folder`; ``warn`` gets one line per
    reason trial folders were not counted."""
    out = pathlib.Path(out_dir)
    campaign, plan, rows = load_campaign_folder(out, campaign_file)
    figure_dir = out / "report" / "figures"
    status = {
        k: sum(r.status == k for r in rows)
        for k in ("completed", "failed", "error", "not_run", "pending", "interrupted", "skipped")
    }
    simulated = sum(r.simulated_s or 0.0 for r in rows)
    wall = sum(r.wall_s or 0.0 for r in rows)
    blocks: list[Block] = [
        ("h1", f"Campaign {campaign.name}"),
        ("p", (campaign.description.strip() + " ") if campaign.description else ""),
        (
            "p",
            f"{len(rows)} trials in {len(campaign.conditions)} conditions: {status['completed']} completed, "
            f"{status['failed']} failed, {status['error']} error(s), {status['not_run']} not run, "
            f"{status['pending'] + status['interrupted']} pending"
            + (f", {status['skipped']} not counted (see the end)" if status["skipped"] else "")
            + f". {simulated:.0f} s simulated in "
            f"{wall / 3600:.2f} trial-hours of wall time. {_placement_text(campaign)}Trial k has seed "
            f"{campaign.seed} + k in every condition.",
        ),
    ]
    for experiment in campaign.experiments:
        blocks.extend(experiment_blocks(campaign, experiment, rows, out, figure_dir))
    listed = {name for e in campaign.experiments for name in e.conditions}
    others = [c for c in campaign.conditions if c.name not in listed]
    if others:
        blocks.append(("h2", "Other conditions"))
        for kind in dict.fromkeys(_TASK_KIND.get(c.task, "grasp") for c in others):
            entries = [
                (c, summarize(c.name, c.display, _trial_rows_of(rows, [c.name])))
                for c in others
                if _TASK_KIND.get(c.task, "grasp") == kind
            ]
            blocks.append(_experiment_table(kind, campaign, entries, {}))
    blocks += _failure_blocks(campaign, rows)
    skipped = skipped_trials(rows)
    for reason, folders in skipped if warn is not None else ():
        shown = ", ".join(folders[:3]) + (f" and {len(folders) - 3} more" if len(folders) > 3 else "")
        warn(f"{out}: {len(folders)} trial folder(s) not counted: {reason} ({shown})")
    if skipped:
        blocks += [
            ("h2", "Trial folders not counted"),
            (
                "p",
                "These folders do not hold the campaign's trial as planned from its campaign.yaml, so "
                "nothing of them is counted above.",
            ),
            Table(("reason", "trials", "folders"), tuple((r, str(len(f)), ", ".join(f)) for r, f in skipped)),
        ]
    return blocks


def _markdown_cell(text: str) -> str:
    return text.replace("|", "\\|")


def to_markdown(blocks: Sequence[Block], base: pathlib.Path) -> str:
    lines = []
    for block in blocks:
        if isinstance(block, Table):
            lines.append("| " + " | ".join(block.headers) + " |")
            lines.append("|" + "---|" * len(block.headers))
            lines += ["| " + " | ".join(_markdown_cell(c) for c in row) + " |" for row in block.rows]
            lines.append("")
        elif block[0] == "img":
            lines += [f"![{block[2]}]({pathlib.Path(block[1]).relative_to(base).as_posix()})", ""]
        elif block[0] in ("h1", "h2"):
            lines += [("#" if block[0] == "h1" else "##") + " " + block[1], ""]
        elif block[1]:
            lines += [block[1], ""]
    return "\n".join(lines)


_CSS = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
    "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 7px}"
    "th{background:#f3f3f3}img{max-width:100%}"
)


def _inline_code(text: str) -> str:
    """Escape, then the two Markdown marks the blocks use (`code`, **bold**)."""
    parts = html.escape(text).split("`")
    text = "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))
    parts = text.split("**")
    return "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))


def to_html(blocks: Sequence[Block], title: str) -> str:
    body = []
    for block in blocks:
        if isinstance(block, Table):
            head = "".join(f"<th>{html.escape(h)}</th>" for h in block.headers)
            rows = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in block.rows)
            body.append(f"<table><tr>{head}</tr>{rows}</table>")
        elif block[0] == "img":
            data = base64.b64encode(pathlib.Path(block[1]).read_bytes()).decode()
            body.append(f'<img alt="{html.escape(block[2])}" src="data:image/png;base64,{data}">')
        elif block[0] in ("h1", "h2"):
            body.append(f"<{block[0]}>{html.escape(block[1])}</{block[0]}>")
        elif block[1]:
            body.append(f"<p>{_inline_code(block[1])}</p>")
    return (
        f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{_CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def write_report(
    out_dir: str | pathlib.Path,
    campaign_file: str | pathlib.Path | None = None,
    warn: Callable[[str], None] | None = None,
) -> tuple[pathlib.Path, pathlib.Path]:
    """Write ``report/report.md`` and ``report/report.html`` into a campaign folder;
    ``warn`` gets one line per reason trial folders were not counted."""
    out = pathlib.Path(out_dir)
    blocks = build_report(out, campaign_file, warn)
    report_dir = out / "report"
    report_dir.mkdir(parents=True, exist_ok=True)
    md, page = report_dir / "report.md", report_dir / "report.html"
    md.write_text(to_markdown(blocks, report_dir))
    title = next((b[1] for b in blocks if not isinstance(b, Table) and b[0] == "h1"), "campaign")
    page.write_text(to_html(blocks, title))
    return md, page
