"""Drake-free planning core: splines, action spaces, CEM, rollouts, receding-horizon planner.

Modules (import from them directly; this package imports nothing so that
``primitives`` may depend on ``core.array_checks`` without an import cycle):

* ``spline``       -- K-knot interpolation (zero / linear / cubic not-a-knot), slerp.
* ``rotations``    -- vectorised quaternion / rotation-vector helpers (w, x, y, z).
* ``action_space`` -- latent knot -> command: joint, primitive + residual, arm + hand.
* ``cem``          -- cross-entropy sampling and elite refit with explore/refine floors.
* ``rollout``      -- threaded MuJoCo rollouts with per-step constraints, early stop.
* ``plan``         -- immutable plans and the receding-horizon shift.
* ``planner``      -- ``SamplingPlanner``: one update = shift, sample, roll out, refit.
* ``validation``   -- argument checks shared by the above.
"""
