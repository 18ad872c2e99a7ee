"""Human-readable summary of a compiled scene (``primpc scene show``)."""

from __future__ import annotations

import mujoco
import numpy as np

_JOINT_TYPES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


def scene_summary(model: mujoco.MjModel, object_af_m: float | None = None) -> str:
    """Bodies, joints, actuators, object geometry and the contacts that count as a drop."""
    name = lambda obj, i: mujoco.mj_id2name(model, obj, i) or f"#{i}"  # noqa: E731
    model_name = bytes(model.names).split(b"\0", 1)[0].decode()
    lines = [
        f"model '{model_name}': "
        f"nq={model.nq} nv={model.nv} nu={model.nu} timestep={model.opt.timestep * 1e3:g} ms "
        f"integrator={mujoco.mjtIntegrator(model.opt.integrator).name} cone={mujoco.mjtCone(model.opt.cone).name}"
    ]
    lines.append(
        f"bodies ({model.nbody - 1}): " + ", ".join(name(mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, model.nbody))
    )
    lines.append(f"joints ({model.njnt}):")
    for j in range(model.njnt):
        kind = _JOINT_TYPES[int(model.jnt_type[j])]
        rng = (
            f" range [{model.jnt_range[j, 0]:+.3f}, {model.jnt_range[j, 1]:+.3f}] rad"
            if kind == "hinge" and model.jnt_limited[j]
            else ""
        )
        lines.append(f"  {name(mujoco.mjtObj.mjOBJ_JOINT, j):<18} {kind}{rng}")
    lines.append(f"actuators ({model.nu}):")
    for a in range(model.nu):
        kp, kv = model.actuator_gainprm[a, 0], -model.actuator_biasprm[a, 2]
        force = f" |tau| <= {model.actuator_forcerange[a, 1]:g} N m" if model.actuator_forcelimited[a] else ""
        lines.append(
            f"  {name(mujoco.mjtObj.mjOBJ_ACTUATOR, a):<18} position kp={kp:g} kv={kv:g}"
            f" ctrl [{model.actuator_ctrlrange[a, 0]:+.3f}, {model.actuator_ctrlrange[a, 1]:+.3f}]{force}"
        )
    obj = model.body("object")
    size = f"{object_af_m * 1e3:g} mm across flats, " if object_af_m else ""
    lines.append(
        f"object: hexagonal prism, {size}mass {obj.mass[0] * 1e3:g} g, "
        f"friction {model.geom('object').friction[0]:g}, start {np.round(model.qpos0[:3], 4).tolist()} m"
    )
    drops = [model.sensor(i) for i in range(model.nsensor) if model.sensor_type[i] == mujoco.mjtSensor.mjSENS_CONTACT]
    lines.append("contact sensors (object-table = drop):")
    for s in drops:
        other = mujoco.mj_id2name(model, s.reftype[0], s.refid[0])
        lines.append(f"  {s.name:<22} object <-> {other}" + ("   [drop]" if other in ("table", "floor") else ""))
    keys = [model.key(k).name for k in range(model.nkey)]
    lines.append(f"keyframes: {', '.join(keys) or 'none'}")
    return "\n".join(lines)
