"""Typed run configs, loaded from YAML with ``pydrake.common.yaml.yaml_load_typed`` and
checked once: ``simulation`` (``SimulationConfig`` and its parts: plant, twin, logging,
controller), ``hardware`` (``HardwareConfig``: the controller on the lab stack, its drivers
and object-pose source) and ``campaign`` (``CampaignConfig``: conditions x trials)."""
