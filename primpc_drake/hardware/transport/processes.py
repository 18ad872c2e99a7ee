"""Starting and stopping the hardware processes together (no Drake here).

``primpc hardware --emulate`` starts the emulated hand and the Allegro driver as child
processes (``primpc driver emulator`` / ``primpc driver allegro``), runs the controller
itself, and stops them all -- drivers before the emulator, so the hand gets its zero
torque and SYSTEM_OFF -- when the run ends, on Ctrl-C, or when any child exits (a
faulted driver exits 1). Children are in their own sessions (a Ctrl-C reaches only the
supervisor, which stops them in order) and get SIGTERM if the supervisor dies
(``PR_SET_PDEATHSIG``), so no driver outlives its controller unnoticed.
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import pathlib
import signal
import subprocess
import sys
import time

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


def primpc_command(*args: str) -> list[str]:
    """``primpc ARGS`` run by this interpreter (works inside a virtual environment)."""
    return [sys.executable, "-m", "primpc_drake.cli", *args]


@dataclasses.dataclass
class Child:
    name: str
    process: subprocess.Popen
    log_path: pathlib.Path

    def log_text(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def last_line(self) -> str:
        lines = [line for line in self.log_text().splitlines() if line.strip()]
        return lines[-1] if lines else ""


class ProcessGroup:
    """Children started in order, stopped in reverse order."""

    def __init__(self, log_dir: pathlib.Path):
        self.log_dir = pathlib.Path(log_dir)
        self.children: list[Child] = []

    def spawn(self, name: str, argv: list[str], env: dict[str, str] | None = None) -> Child:
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "w")  # noqa: SIM115 - the child owns it
        try:
            process = subprocess.Popen(
                argv,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
                preexec_fn=_die_with_parent,
                env=None if env is None else {**os.environ, **env},
            )
        finally:
            log.close()
        child = Child(name, process, log_path)
        self.children.append(child)
        return child

    def wait_for_line(self, child: Child, text: str, timeout_s: float) -> None:
        """Block until ``text`` appears in the child's log; RuntimeError if it exits or times out."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if text in child.log_text():
                return
            if child.process.poll() is not None:
                raise RuntimeError(
                    f"{child.name} exited with status {child.process.returncode} before it was ready: "
                    f"{child.last_line()}"
                )
            time.sleep(0.02)
        raise RuntimeError(f"{child.name} not ready within {timeout_s:g} s (log: {child.log_path})")

    def exited(self) -> Child | None:
        """The first child that has exited, if any."""
        for child in self.children:
            if child.process.poll() is not None:
                return child
        return None

    def stop_all(self, timeout_s: float = 5.0) -> dict[str, int | None]:
        """SIGINT each child, newest first, waiting for each; SIGKILL what does not stop."""
        codes: dict[str, int | None] = {}
        for child in reversed(self.children):
            process = child.process
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout_s)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait(timeout_s)
            codes[child.name] = process.returncode
        return codes


_FLOOR_CODE = """
import json, os, sys, time
seconds, priority = float(sys.argv[1]), int(sys.argv[2])
if priority > 0:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError:
        pass
late, next_s = [], time.monotonic()
for _ in range(int(seconds / 0.003)):
    next_s += 0.003
    while (left := next_s - time.monotonic()) > 0:
        time.sleep(min(left, 0.001))
    late.append(time.monotonic() - next_s)
late.sort()
print(json.dumps({"p99": late[int(0.99 * (len(late) - 1))], "max": late[-1], "samples": len(late)}))
"""


def measure_wakeup_floor(seconds: float = 5.0, priority: int = 50) -> dict:
    """How late a bare 3 ms loop (SCHED_FIFO ``priority``, no work) wakes on this machine
    now: the floor under any driver's period jitter here (p99 / max s)."""
    import json

    result = subprocess.run(
        [sys.executable, "-c", _FLOOR_CODE, str(seconds), str(priority)],
        capture_output=True,
        text=True,
        timeout=seconds + 30,
    )
    return json.loads(result.stdout) if result.returncode == 0 else {"error": result.stderr.strip()[-200:]}
