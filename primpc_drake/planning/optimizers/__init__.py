"""Sampling-based optimisers of the planner's knots, selectable by config
(``controller.planner.optimizer: !MppiConfig {temperature: 0.1}`` in YAML, ``--optimizer``
on the command line). Adding one: a file with its config dataclass and an ``Optimizer``
subclass (``base``) and its line in :data:`OPTIMIZERS`; the YAML union
:data:`OptimizerConfig` follows from it."""

from __future__ import annotations

import functools
import operator

from primpc_drake.planning.optimizers.base import Optimizer, SamplingState
from primpc_drake.planning.optimizers.cem import Cem, CemConfig
from primpc_drake.planning.optimizers.mppi import Mppi, MppiConfig
from primpc_drake.planning.optimizers.predictive_sampling import PredictiveSampling, PredictiveSamplingConfig

# config class -> (command-line name, optimiser class)
OPTIMIZERS: dict[type, tuple[str, type[Optimizer]]] = {
    CemConfig: ("cem", Cem),
    MppiConfig: ("mppi", Mppi),
    PredictiveSamplingConfig: ("predictive_sampling", PredictiveSampling),
}
# The tagged union of the configs for YAML (``!MppiConfig``), in OPTIMIZERS order.
OptimizerConfig = functools.reduce(operator.or_, OPTIMIZERS)


def make_optimizer(config: object, num_samples: int) -> Optimizer:
    """The optimiser ``config`` selects, drawing ``num_samples`` candidates."""
    try:
        _, cls = OPTIMIZERS[type(config)]
    except KeyError:
        known = [c.__name__ for c in OPTIMIZERS]
        raise ValueError(f"unknown optimizer config {type(config).__name__}; known: {known}") from None
    return cls(config, num_samples)


def optimizer_names() -> list[str]:
    """The command-line names, in :data:`OPTIMIZERS` order."""
    return [name for name, _ in OPTIMIZERS.values()]


def optimizer_config(name: str) -> object:
    """The default config of the optimiser called ``name`` on the command line."""
    for config_type, (known, _) in OPTIMIZERS.items():
        if known == name:
            return config_type()
    raise ValueError(f"unknown optimizer {name!r}; known: {optimizer_names()}")


__all__ = [
    "OPTIMIZERS",
    "Optimizer",
    "OptimizerConfig",
    "SamplingState",
    "make_optimizer",
    "optimizer_config",
    "CemConfig",
    "MppiConfig",
    "PredictiveSamplingConfig",
]
