"""Report figures in the spirit of the paper's (Figs. 3-7), from condition summaries.

Each ``*_figure`` takes the experiment's conditions with their summaries (in table
order) and writes one PNG; a figure with nothing to show (say, no successful turn yet)
still renders, with "no data" where the points would be, so a quick campaign's report
is complete. Matplotlib runs headless (Agg).
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence

import numpy as np

from primpc_drake.campaigns.aggregate import ConditionSummary
from primpc_drake.config.campaign import ConditionConfig

Entry = tuple[ConditionConfig, ConditionSummary]
_MARKERS = ("o", "s", "^", "D", "v", "P")


def _plt():
    from primpc_drake.core.headless_plots import pyplot

    return pyplot()


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def _no_data(ax, text: str = "no data") -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.5")


def _strip(ax, labels: Sequence[str], samples: Sequence[Sequence[float]], ylabel: str) -> None:
    """One column of jittered points per label, with the median as a bar."""
    rng = np.random.default_rng(0)  # fixed jitter: the same data draw the same figure
    for i, values in enumerate(samples):
        values = np.asarray(values, dtype=float)
        if values.size:
            ax.scatter(i + rng.uniform(-0.15, 0.15, values.size), values, s=14, alpha=0.7)
            ax.hlines(np.median(values), i - 0.3, i + 0.3, color="k", lw=2)
        else:
            ax.text(i, 0.5, "none", transform=ax.get_xaxis_transform(), ha="center", color="0.5")
    ax.set_xticks(range(len(labels)), labels, rotation=20, ha="right")
    ax.set_xlim(-0.6, len(labels) - 0.4)
    ax.set_ylabel(ylabel)


def _ratio(summary: ConditionSummary) -> float:
    return np.nan if summary.success_ratio is None else summary.success_ratio


def budget_figure(entries: Sequence[Entry], path: pathlib.Path, samples: Mapping[str, int]) -> pathlib.Path:
    """Fig. 3: speed (mean +- SD) and success ratio vs N per series; max rotation per
    attempt below; mean update time under each N. ``samples``: condition -> its N."""
    plt = _plt()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    right = top.twinx()
    series = list(dict.fromkeys(c.series for c, _ in entries))
    ns = sorted({samples[c.name] for c, _ in entries})
    for k, name in enumerate(series):
        rows = sorted(((samples[c.name], s) for c, s in entries if c.series == name), key=lambda t: t[0])
        n = np.array([t[0] for t in rows], dtype=float)
        mean = np.array([np.nan if s.mean_turn_speed_deg_s is None else s.mean_turn_speed_deg_s for _, s in rows])
        sd = np.array([np.nan if s.sd_turn_speed_deg_s is None else s.sd_turn_speed_deg_s for _, s in rows])
        marker = _MARKERS[k % len(_MARKERS)]
        top.errorbar(n, mean, yerr=sd, marker=marker, capsize=3, label=f"{name}: speed")
        right.plot(n, [_ratio(s) for _, s in rows], marker=marker, ls="--", mfc="none", label=f"{name}: success")
        per_attempt = [np.asarray(s.max_rotation_per_attempt_deg) for _, s in rows]
        bottom.errorbar(
            n,
            [a.mean() if a.size else np.nan for a in per_attempt],
            yerr=[a.std(ddof=1) if a.size > 1 else 0.0 for a in per_attempt],
            marker=marker,
            capsize=3,
            label=name,
        )
    top.set_ylabel("successful-turn speed [deg/s]")
    right.set_ylabel("success ratio")
    right.set_ylim(-0.05, 1.05)
    handles = top.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    top.legend(handles, [h.get_label() for h in handles], fontsize=7, loc="best")
    if not any(s.turn_speeds_deg_s for _, s in entries):
        _no_data(top, "no successful turn yet")
    bottom.set_ylabel("max rotation per attempt [deg]")
    bottom.legend(fontsize=7)
    updates = {}
    for c, s in entries:
        if s.mean_update_s is not None:
            updates.setdefault(samples[c.name], []).append(s.mean_update_s)
    bottom.set_xticks(ns, [f"N={n}\n" + (f"{1e3 * np.mean(updates[n]):.0f} ms" if n in updates else "n/a") for n in ns])
    bottom.set_xlabel("rollout budget N (mean MPC update time)")
    return _save(fig, path)


def _speeds_and_ratios(
    entries: Sequence[Entry], path: pathlib.Path, pooled: ConditionSummary | None, second: str = "ratio"
) -> pathlib.Path:
    """Turn speeds per condition (left) and per-trial success ratios or drops (right)."""
    plt = _plt()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    speeding = [(c, s) for c, s in entries if s.turn_speeds_deg_s] or list(entries)
    _strip(
        left,
        [c.display for c, _ in speeding],
        [s.turn_speeds_deg_s for _, s in speeding],
        "successful-turn speed [deg/s]",
    )
    labels = [c.display for c, _ in entries]
    if second == "drops":
        right.bar(range(len(entries)), [s.drops for _, s in entries], color="tab:red")
        right.set_xticks(range(len(labels)), labels, rotation=20, ha="right")
        right.set_ylabel("object drops (all trials)")
    else:
        samples = [s.trial_success_ratios for _, s in entries]
        if pooled is not None:
            labels, samples = labels + [pooled.label], samples + [pooled.trial_success_ratios]
        _strip(right, labels, samples, "success ratio per trial")
        right.set_ylim(-0.05, 1.05)
        if pooled is not None and pooled.success_ratio is not None:
            right.bar(len(labels) - 1, pooled.success_ratio, width=0.6, alpha=0.25, color="0.4")
    return _save(fig, path)


def ablation_figure(
    entries: Sequence[Entry], path: pathlib.Path, pooled: ConditionSummary | None = None
) -> pathlib.Path:
    """Fig. 4: speeds of Ours / No constraint, success ratios incl. the pooled ablations."""
    return _speeds_and_ratios(entries, path, pooled)


def object_size_figure(entries: Sequence[Entry], path: pathlib.Path) -> pathlib.Path:
    """Fig. 5: speeds and success ratios per object size."""
    return _speeds_and_ratios(entries, path, None)


def mismatch_figure(entries: Sequence[Entry], path: pathlib.Path) -> pathlib.Path:
    """Fig. 6: speeds and drops per twin perturbation."""
    return _speeds_and_ratios(entries, path, None, second="drops")


def reorientation_figure(
    entries: Sequence[Entry], path: pathlib.Path, trace: dict | None, durations: Sequence[Sequence[tuple[float, str]]]
) -> pathlib.Path:
    """Fig. 7: heading trace of one trial (left); each trial's active duration (right):
    circle = completed, cross = ended by a drop, bar = ran out of time (our trials can be
    shorter than the sequence). ``durations[i]``: (s, "completed" | "dropped" | "ended")
    of condition i's trials."""
    plt = _plt()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    if trace:
        if trace.get("heading_desired_deg"):
            left.plot(trace["heading_time_s"], trace["heading_desired_deg"], "k--", label="desired")
        left.plot(trace["heading_time_s"], trace["heading_measured_deg"], label="measured")
        left.legend(fontsize=8)
        left.set_title(trace.get("title", ""), fontsize=9)
    else:
        _no_data(left, "no heading trace logged")
    left.set_xlabel("time [s]")
    left.set_ylabel("object heading [deg]")
    style = {
        "completed": dict(marker="o", facecolors="none", edgecolors="tab:blue"),
        "dropped": dict(marker="x", color="tab:red"),
        "ended": dict(marker="|", color="0.4", s=80),
    }
    for i, trials in enumerate(durations):
        for j, (seconds, outcome) in enumerate(trials):
            right.scatter(seconds, i + 0.08 * (j - len(trials) / 2), **style[outcome])
    right.set_yticks(range(len(entries)), [c.display for c, _ in entries])
    right.set_ylim(-0.5, len(entries) - 0.5)
    right.set_xlabel("active duration [s] (o completed, x dropped, | time up)")
    return _save(fig, path)


def binary_figure(entries: Sequence[Entry], path: pathlib.Path, title: str) -> pathlib.Path:
    """Success ratio with counts per condition (grasping, arm-hand)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ratios = [s.success_count[0] / s.success_count[1] if s.success_count[1] else 0.0 for _, s in entries]
    ax.bar(range(len(entries)), ratios, color="tab:green")
    for i, (_, s) in enumerate(entries):
        ax.text(i, ratios[i] + 0.02, f"{s.success_count[0]}/{s.success_count[1]}", ha="center")
    ax.set_xticks(range(len(entries)), [c.display for c, _ in entries])
    ax.set_ylim(0, 1.15)
    ax.set_ylabel("trial success ratio")
    ax.set_title(title, fontsize=9)
    return _save(fig, path)
