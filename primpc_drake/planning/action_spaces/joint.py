"""Joint space: the latent *is* the joint command -- the paper's "No primitive" baseline."""

from __future__ import annotations

import dataclasses

import numpy as np

from primpc_drake.core.array_checks import as_float_array
from primpc_drake.planning.action_spaces.base import ActionSpace, checked_floors, checked_range


@dataclasses.dataclass(frozen=True, eq=False)
class JointSpace(ActionSpace):
    """Latent = joint command (rad), one dimension per actuator.

    ``sigma_explore``/``sigma_refine`` (rad): scalar or per-actuator std floors; the
    paper's No-primitive sweep uses 0.5/1.0/1.5 rad with refine = 0.1 explore.
    """

    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    sigma_explore: float | np.ndarray = 1.0
    sigma_refine: float | np.ndarray = 0.1
    latent_low: np.ndarray = dataclasses.field(init=False)
    latent_high: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        low, high = checked_range("JointSpace", self.ctrl_low, self.ctrl_high)
        explore, refine = checked_floors("JointSpace", self.sigma_explore, self.sigma_refine, low.size)
        for name, value in (
            ("ctrl_low", low),
            ("ctrl_high", high),
            ("sigma_explore", explore),
            ("sigma_refine", refine),
            ("latent_low", low),
            ("latent_high", high),
        ):
            object.__setattr__(self, name, value)

    @property
    def dim(self) -> int:
        return self.ctrl_low.size

    @property
    def ncontrol(self) -> int:
        return self.ctrl_low.size

    def decode(self, latent: np.ndarray) -> np.ndarray:
        return np.clip(self._check_latent("latent", latent), self.ctrl_low, self.ctrl_high)

    def floors(self) -> tuple[np.ndarray, np.ndarray]:
        return self.sigma_explore, self.sigma_refine

    def latent_from_control(self, control: np.ndarray) -> np.ndarray:
        u = as_float_array("control", control, (self.ncontrol,))
        return np.clip(u, self.ctrl_low, self.ctrl_high)
