"""Every run stops the same way on SIGINT and SIGTERM, however it was started: exit 130,
the last stderr line ``primpc: interrupted``, no traceback, and a run folder that says
``interrupted`` with the signals logged until then. Real subprocesses of ``primpc``."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from primpc_drake.run.run_folder import read_run_folder

SIM = ["sim", "hold", "--seconds", "60", "--samples", "8", "--threads", "1", "--quiet", "--no-plots", "--no-replay"]


def _start(argv: list[str], cwd: pathlib.Path, ignore_sigint: bool = False) -> subprocess.Popen:
    def ignore() -> None:  # what a non-interactive shell does to a job it starts in the background
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    return subprocess.Popen(
        [sys.executable, "-m", "primpc_drake.cli", *argv],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=ignore if ignore_sigint else None,
        env={**os.environ, "PRIMPC_TRACEBACK": ""},
    )


def _wait_for(path: pathlib.Path, process: subprocess.Popen, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.1)


def _stop(process: subprocess.Popen, sig: int) -> tuple[int, str, str]:
    process.send_signal(sig)
    try:
        out, err = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        process.kill()
        pytest.fail(f"still running 60 s after signal {sig}")
    return process.returncode, out, err


def _assert_interrupted(code: int, out: str, err: str) -> None:
    # 130, or killed by SIGINT (what a shell reports as 130 too): CPython ends a process by
    # SIGINT when an interrupt passed through a C extension's import, whatever main returned.
    assert code in (130, -signal.SIGINT), (code, out, err)
    assert "Traceback" not in err and "internal error" not in err, err
    assert err.strip().splitlines()[-1] == "primpc: interrupted", err


@pytest.mark.parametrize(
    "sig, ignore_sigint",
    [(signal.SIGTERM, False), (signal.SIGINT, False), (signal.SIGINT, True)],
    ids=["sigterm", "sigint", "sigint-started-ignored"],
)
def test_a_stopped_sim_exits_130_and_its_folder_says_interrupted_with_the_signals_so_far(tmp_path, sig, ignore_sigint):
    process = _start([*SIM, "--out", "run"], tmp_path, ignore_sigint)
    _wait_for(tmp_path / "run" / "config.yaml", process)
    time.sleep(2.0)  # into the simulation loop
    _assert_interrupted(*_stop(process, sig))
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    assert 0.0 < metrics["simulated_s"] < 60.0
    run = read_run_folder(tmp_path / "run")  # readable, and checked as any reader checks it
    t, _ = run.signals["true_state"]
    assert t[-1] == pytest.approx(metrics["simulated_s"], abs=0.02)


@pytest.mark.parametrize("delay_s", [0.3, 1.0])
def test_a_signal_while_the_command_starts_is_one_line_and_no_traceback(tmp_path, delay_s):
    process = _start([*SIM, "--out", "run"], tmp_path)
    time.sleep(delay_s)  # importing, building the diagram
    _assert_interrupted(*_stop(process, signal.SIGTERM))
    if (tmp_path / "run" / "metrics.json").exists():  # a fast start: the run had begun
        assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "interrupted"


def test_main_restores_the_signal_handlers_it_replaced():
    from primpc_drake.cli import main

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert main(["bench", "octopus"]) != 0
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_an_interrupt_that_reaches_main_is_one_line_and_exit_130(monkeypatch, capsys):
    from primpc_drake.bench import scene_bench
    from primpc_drake.cli import main

    def interrupted(argv):
        raise KeyboardInterrupt

    monkeypatch.setattr(scene_bench, "run_scene_bench", interrupted)
    assert main(["bench", "scene"]) == 130
    assert capsys.readouterr().err.strip() == "primpc: interrupted"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_while_the_record_is_written_is_noted_not_raised(sig):
    """Inside ``stop_signals_deferred`` a stop signal does not cut the writing short; it is
    remembered, and outside it (under ``stop_signals_interrupt``) it raises as Ctrl-C does."""
    from primpc_drake.core import stop_signals

    with stop_signals.stop_signals_interrupt():
        with stop_signals.stop_signals_deferred():
            os.kill(os.getpid(), sig)
            time.sleep(0.05)  # the handler runs at the next bytecode boundary
            written = True
        assert written and stop_signals.received == [sig]
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), sig)
            time.sleep(0.5)
    assert stop_signals.received == [sig, sig]
