"""``primpc campaign run FILE`` / ``primpc campaign report DIR``. Each handler is set as
``func`` on its parser and returns the exit status (130 when a run was interrupted, so
scripts can tell a finished campaign from a stopped one; 1 when trials did not complete).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import signal
import sys

RAY_ADDRESS = re.compile(r"^(auto|local|(ray://)?[A-Za-z0-9_.-]+:[0-9]{1,5})$")


def _warn(message: str) -> None:
    print(f"primpc: warning: {message}", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    from primpc_drake.campaigns.runner import campaign_folder_check, default_workers, run_campaign
    from primpc_drake.campaigns.trials import estimate_campaign, plan_trials
    from primpc_drake.config.campaign import load_campaign
    from primpc_drake.core.paths import check_output_dir

    campaign = load_campaign(args.file)
    out = pathlib.Path(args.out) if args.out is not None else pathlib.Path("runs") / "campaigns" / campaign.name
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise ValueError(f"--workers must be in [1, 1024], got {args.workers}")
    if args.ray is not None and not RAY_ADDRESS.match(args.ray):
        raise ValueError(f"--ray must be 'auto', 'local', 'ray://HOST:PORT' or 'HOST:PORT', got {args.ray!r}")
    check_output_dir(out, "--out", "campaign", **campaign_folder_check(campaign.name))
    if args.dry_run:
        specs = plan_trials(campaign)
        workers = args.workers or default_workers(campaign.threads_per_trial)
        for condition in campaign.conditions:
            mine = [s for s in specs if s.condition == condition.name]
            print(
                f"{condition.name:>22}: {len(mine)} x {mine[0].duration_s:g} s, task {condition.task}, "
                f"N = {mine[0].num_samples}, ~{sum(s.estimated_core_s for s in mine) / 60:.0f} CPU-min"
            )
        cores = min(workers * campaign.threads_per_trial, os.cpu_count() or 1)
        print(f"total: {estimate_campaign(specs).describe(cores)}; output {out}")
        return 0
    summary = run_campaign(
        campaign,
        out,
        workers=args.workers,
        ray_address=args.ray,
        progress=not args.quiet,
        retry_failed=args.retry_failed,
        campaign_file=args.file,
    )
    print(summary.describe())
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a second stop during the report just ends it
    if not args.no_report:
        try:
            from primpc_drake.campaigns.report import write_report

            md, page = write_report(out, warn=_warn)
            print(f"report: {md} and {page}")
        except Exception as exc:  # noqa: BLE001 -- the trials are safe; the report can be redone
            print(
                f"report not written ({type(exc).__name__}: {exc}); retry with: primpc campaign report {out}",
                file=sys.stderr,
            )
    print(f"campaign folder: {out}")
    if summary.status == "interrupted":
        return 130
    unfinished = summary.total - summary.completed - summary.already_completed
    if unfinished:
        print(
            f"primpc: error: {unfinished} of {summary.total} trials did not complete ({summary.failed} failed, "
            f"{summary.errors} error(s), {summary.not_run} not run, {summary.already_failed} failed earlier); "
            f"see their log.txt under {out}",
            file=sys.stderr,
        )
        return 1
    return 0


def _report(args: argparse.Namespace) -> int:
    from primpc_drake.campaigns.report import write_report

    md, page = write_report(args.dir, args.campaign, warn=_warn)
    print(f"wrote {md} and {page}")
    return 0


def add_campaign_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``primpc campaign run|report``."""
    parser = subparsers.add_parser(
        "campaign",
        help="run experiment campaigns (conditions x trials) and report their statistics",
        description="Campaigns of closed-loop simulations declared in YAML (see campaigns/*.yaml and "
        "primpc_drake/config/campaign.py).",
    )
    commands = parser.add_subparsers(dest="campaign_command", required=True, metavar="SUBCOMMAND")
    run = commands.add_parser(
        "run",
        help="run a campaign's unfinished trials (resumes: finished trials are kept)",
        description="One run folder per trial in OUT/<condition>/trial_<k>; rerunning resumes. Locally a "
        "process pool of cores // threads_per_trial workers; --ray runs on a Ray cluster.",
    )
    run.add_argument("file", help="campaign YAML (e.g. campaigns/quick.yaml)")
    run.add_argument("--out", default=None, help="campaign folder (default runs/campaigns/<name>)")
    run.add_argument(
        "--workers", type=int, default=None, help="trials at once on this machine (default: cores // threads_per_trial)"
    )
    run.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS",
        help="run on a Ray cluster: 'auto', 'ray://host:10001', or 'local' to start one here (needs the 'ray' extra)",
    )
    run.add_argument(
        "--retry-failed",
        action="store_true",
        help="also rerun trials that failed because no grasp was found for their placement",
    )
    run.add_argument("--dry-run", action="store_true", help="print the trials and the cost estimate, run nothing")
    run.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    report = commands.add_parser("report", help="write DIR/report/report.md and report.html")
    report.add_argument("dir", help="campaign folder (the --out of campaign run)")
    report.add_argument(
        "--campaign",
        default=None,
        metavar="FILE",
        help="take labels, paper numbers and experiments from this campaign YAML "
        "(same conditions) instead of the folder's copy; trials are not rerun",
    )
    report.set_defaults(func=_report)
    return parser
