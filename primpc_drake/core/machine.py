"""What machine a benchmark ran on, printed with every table."""

from __future__ import annotations

import os
import platform


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import mujoco

    return (
        f"machine: {cpu}, {os.cpu_count()} logical cores, Python {platform.python_version()}, "
        f"MuJoCo {mujoco.__version__}"
    )
