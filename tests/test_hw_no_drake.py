"""The hardware layer imports neither Drake nor franky (optional) at import time."""

import pathlib
import re
import subprocess
import sys

import primpc_drake.hardware as hardware

HARDWARE_DIR = pathlib.Path(hardware.__file__).parent


def test_no_drake_import_in_hardware_sources():
    pattern = re.compile(r"^\s*(import|from)\s+(pydrake|drake)\b", re.MULTILINE)
    offenders = [p.name for p in HARDWARE_DIR.glob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_importing_every_hardware_module_loads_no_drake():
    modules = sorted(f"primpc_drake.hardware.{p.stem}" for p in HARDWARE_DIR.glob("*.py") if p.stem != "__init__")
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in modules)
        + "bad = [m for m in sys.modules if m.split('.')[0] in ('pydrake', 'franky')]\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
