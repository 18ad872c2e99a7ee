"""The hardware layer imports neither Drake's systems nor franky (optional) at import time.

The driver processes may use Drake's LCM message classes (``from drake import lcmt_*``,
the pure-Python ``drake`` lcmtypes package), never ``pydrake``.
"""

import pathlib
import re
import subprocess
import sys

import primpc_drake.hardware as hardware

HARDWARE_DIR = pathlib.Path(hardware.__file__).parent
SUBPACKAGES = {"allegro", "franka", "mocap", "transport"}


def test_no_pydrake_import_in_hardware_sources():
    pydrake = re.compile(r"^\s*(import|from)\s+pydrake\b", re.MULTILINE)
    other_drake = re.compile(r"^\s*(import drake\b|from drake import (?!lcmt_))", re.MULTILINE)
    sources = sorted(HARDWARE_DIR.rglob("*.py"))
    # Every subpackage's modules, not only the top level.
    assert {p.relative_to(HARDWARE_DIR).parts[0] for p in sources if p.parent != HARDWARE_DIR} == SUBPACKAGES
    offenders = [str(p.relative_to(HARDWARE_DIR)) for p in sources if pydrake.search(p.read_text())]
    offenders += [str(p.relative_to(HARDWARE_DIR)) for p in sources if other_drake.search(p.read_text())]
    assert offenders == []


def test_importing_every_hardware_module_loads_no_drake():
    modules = sorted(
        "primpc_drake.hardware." + ".".join(p.relative_to(HARDWARE_DIR).with_suffix("").parts)
        for p in HARDWARE_DIR.rglob("*.py")
        if p.stem != "__init__"
    )
    assert {m.split(".")[2] for m in modules} == SUBPACKAGES
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in modules)
        + "bad = [m for m in sys.modules if m.split('.')[0] in ('pydrake', 'franky')]\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr


def test_the_allegro_driver_process_path_loads_no_pydrake():
    code = (
        "import sys\n"
        "from primpc_drake.hardware.allegro.lcm_driver import AllegroLcmDriverConfig, decode_allegro_command\n"
        "from drake import lcmt_allegro_command, lcmt_allegro_status\n"
        "m = lcmt_allegro_command(); m.num_joints = 16; m.joint_position = [0.0] * 16\n"
        "decode_allegro_command(lcmt_allegro_command.decode(m.encode()))\n"
        "AllegroLcmDriverConfig()\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pydrake', 'mujoco')]\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
