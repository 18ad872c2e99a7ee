#!/usr/bin/env bash
# Run (or resume) a campaign into results/NAME and commit its finished trials' small
# files (trial.json, log.txt, metrics.json, config.yaml; .gitignore keeps the signals
# out) as it goes, so a later session on a fresh machine resumes instead of rerunning:
#   tools/run_campaign_committing.sh campaigns/robustness.yaml results/robustness [run flags...]
# One commit per session: the first one is "results/NAME: N finished trial(s) [campaign
# progress]"; later ones amend it while it is still HEAD (someone else's commit on top:
# a new progress commit). PRIMPC_COMMIT_EVERY_S sets the seconds between looks (120).
set -u
campaign=$1; out=$2; shift 2
every_s=${PRIMPC_COMMIT_EVERY_S:-120}
name=$(basename "$out")
committed=-1
progress_commit=  # this session's progress commit, while it is HEAD
commit() {
  local finished message
  finished=$(find "$out" -name trial.json 2>/dev/null | wc -l)
  # No new trial: nothing to commit, except at the end (the final report).
  [ "$finished" -eq "$committed" ] && [ "${1:-}" != final ] && return
  # The campaign's own files and finished trials only: a running trial's folder (its
  # log so far) stays out of git until its trial.json exists.
  find "$out" -maxdepth 1 -type f -exec git add -- {} + 2>/dev/null
  for sub in report figures; do [ -d "$out/$sub" ] && git add -- "$out/$sub" 2>/dev/null; done
  find "$out" -name trial.json -printf '%h\0' | xargs -0 -r git add -- 2>/dev/null
  git diff --cached --quiet -- "$out" && return
  message="results/$name: $finished finished trial(s) [campaign progress]"
  if [ -n "$progress_commit" ] && [ "$(git rev-parse -q --verify HEAD)" = "$progress_commit" ]; then
    git commit -q --amend -m "$message" -- "$out" || return
  else
    git commit -q -m "$message" -- "$out" || return
  fi
  progress_commit=$(git rev-parse HEAD)
  committed=$finished
}
set -m  # the campaign in its own process group: only the forwarded signal reaches it
primpc campaign run "$campaign" --out "$out" --quiet "$@" &
run=$!
# SIGTERM stops a campaign as Ctrl-C does (cli/campaign.py); a script started in the
# background cannot trap SIGINT, so `kill -TERM` this script (or the campaign) to stop.
trap 'kill -TERM $run 2>/dev/null' INT TERM
while kill -0 "$run" 2>/dev/null; do
  sleep "$every_s"
  [ "$(find "$out" -name trial.json | wc -l)" -gt 0 ] && commit
done
wait "$run"; status=$?
primpc campaign report "$out" >/dev/null 2>&1 || true
commit final
exit $status
