"""How much the drop constraint narrows a twin-ensemble planner, seen from a logged run
(docs/log/2026-12-18-rotation-robustness.md): at each given time, a planner with the run's settings and its
ensemble (``twin.ensemble``), reset at the logged command and updated ``--updates``
times from the logged estimate; then its last candidates rolled out in every twin: how
many each twin rejects, and how many survive all of them.

    python docs/log/probes/ensemble_feasibility.py RUN_DIR [--times-s 2,4,6,8] [--updates 3]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from primpc_drake.diagrams.simulation import twin_ensemble
from primpc_drake.planning.ensemble import EnsembleEngine
from primpc_drake.planning.planner import SamplingPlanner
from primpc_drake.planning.rollout import FULLPHYSICS
from primpc_drake.run.run_folder import load_run_twin, logged_twin_state


def ensemble_feasibility(run: str, times_s: list[float], updates: int) -> list[str]:
    config, entry, twin, task, space, signals = load_run_twin(run)
    ensemble = twin_ensemble(entry, config)
    if ensemble is None:
        raise SystemExit(f"{run}: the run planned with one twin (twin.ensemble.num_twins <= 1)")
    planner_config = config.controller.planner.planner_config(config.seed)
    period_s = config.controller.mpc.update_period_s
    lines = ["t (s) | rejected per twin (nominal first) | feasible in every twin | feasible in the nominal twin"]
    engine = EnsembleEngine([twin, *ensemble.models], planner_config.nthread, planner_config.chunk_steps, FULLPHYSICS)
    with SamplingPlanner(twin, task, space, dataclasses.replace(planner_config, seed=config.seed), ensemble) as planner:
        constraint = task.constraint if task.has_constraint else None
        for t in times_s:
            state, u = logged_twin_state(twin, signals, t)
            planner.reset(t, u)
            for k in range(updates):
                planner.update(t + period_s * k, state)
            # The last candidates rolled out again in every twin (the same rollouts).
            results = engine.run(state, planner.last_controls, space.control_spec, constraint)
            violated = np.stack([r.violated for r in results])
            n = violated.shape[1]
            lines.append(
                f"{t:g} | {violated.sum(axis=1).tolist()} of {n} | {int((~violated).all(axis=0).sum())} | "
                f"{int((~violated[0]).sum())}"
            )
    engine.close()
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder of a rotation run with twin.ensemble")
    parser.add_argument("--times-s", default="2,4,6,8")
    parser.add_argument("--updates", type=int, default=3)
    args = parser.parse_args()
    print("\n".join(ensemble_feasibility(args.run, [float(t) for t in args.times_s.split(",")], args.updates)))
