"""Named views into MuJoCo ``sensordata`` arrays recorded by the rollouts."""

from __future__ import annotations

import mujoco
import numpy as np


def sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    """The slice of ``sensordata`` holding sensor ``name``; KeyError naming it if absent."""
    try:
        sensor = model.sensor(name)
    except KeyError:
        raise KeyError(f"model has no sensor named {name!r}") from None
    return slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0]))


def read(sensordata: np.ndarray, where: slice) -> np.ndarray:
    """``sensordata[..., where]`` for any leading shape (N, T, ...)."""
    return np.asarray(sensordata)[..., where]


def any_contact(sensordata: np.ndarray, contact_sensors: list[slice]) -> np.ndarray:
    """(N, T) True where any of the given contact-count sensors reads > 0."""
    violated = np.zeros(np.shape(sensordata)[:-1], dtype=bool)
    for where in contact_sensors:
        violated |= read(sensordata, where)[..., 0] > 0
    return violated


def contact_flags(model: mujoco.MjModel, qpos: np.ndarray, *sensors: str) -> dict[str, np.ndarray]:
    """Per contact-count sensor name, (T,) True where it reads > 0 at each logged qpos.

    Recomputes the sensors offline (one ``mj_forward`` per sample, shared by all the
    names), which is how run metrics read contacts from a log of qpos.
    """
    names = sensors or ("object_table_contact",)
    adrs = [int(model.sensor(name).adr[0]) for name in names]
    data = mujoco.MjData(model)
    flags = np.zeros((len(qpos), len(names)), dtype=bool)
    for i, q in enumerate(np.asarray(qpos, dtype=float)):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        flags[i] = data.sensordata[adrs] > 0
    return {name: flags[:, k] for k, name in enumerate(names)}
