"""Experiment campaigns: conditions x trials of closed-loop runs, statistics, reports.

Modules (import from them directly; this package imports nothing, so that the pure
``statistics`` module loads without Drake):

* ``config``        -- ``CampaignConfig`` / ``ConditionConfig`` / ``ExperimentConfig``,
  ``load_campaign(file)`` (YAML, errors name the field).
* ``trials``        -- ``plan_trials(campaign)`` -> ``TrialSpec`` per trial (its
  SimulationConfig, seed, placement), ``placement_offset``, the cost model.
* ``trial_exec``    -- ``execute_trial(spec, folder)``: one run folder + ``trial.json``.
* ``runner``        -- ``run_campaign(campaign, out, workers=, ray_address=)``: resumable,
  local process pool or Ray (``ray_backend``, optional dependency).
* ``outcomes``      -- ``TrialRow`` per trial from its folder (``load_trial_rows``).
* ``aggregate``     -- ``summarize(rows)`` per condition, ``compare(kind, ref, rows)``.
* ``statistics``    -- ``rank_sum_test`` (exact Wilcoxon rank-sum permutation),
  ``fisher_test`` / ``binary_test`` (Fisher exact), both from scipy.
* ``report``        -- ``write_report(folder)``: Markdown + HTML, tables and figures
  (``figures``).
"""
