"""The maintained tools in ``tools/``: each one is run by a test on tiny input (here, or
in the test of what it makes), so a change that breaks a tool fails the suite."""

from __future__ import annotations

import asyncio
import base64
import json
import pathlib
import subprocess
import sys
import threading

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOOLS = ROOT / "tools"


def test_every_tool_is_run_by_a_test():
    tests = {path: path.read_text() for path in (ROOT / "tests").glob("test_*.py")}
    untested = [
        tool.name
        for tool in sorted(TOOLS.iterdir())
        if tool.is_file() and not any(tool.name in text for text in tests.values())
    ]
    assert untested == []
    assert not (ROOT / "scripts").exists()  # probes live beside their log entries in docs/log/probes/


# What the fake browser sends as its screenshot (the tool writes the bytes it gets).
PIXEL_PNG = base64.b64encode(b"\x89PNG\r\n\x1a\n a page").decode()


class FakeDevTools:
    """Chromium's DevTools endpoint, as far as ``screenshot_meshcat.py`` uses it: ``/json``
    lists one page, whose WebSocket answers every call and sends ``PIXEL_PNG`` as the
    screenshot. Records the methods called."""

    def __init__(self):
        self.methods: list[str] = []
        self.port = 0
        self._ready = threading.Event()
        self._thread = threading.Thread(target=asyncio.run, args=(self._serve(),), daemon=True)

    async def _serve(self) -> None:
        from websockets.asyncio.server import serve

        def http_json(connection, request):
            if request.path == "/json":
                url = f"ws://127.0.0.1:{self.port}/devtools/page/1"
                return connection.respond(200, json.dumps([{"type": "page", "webSocketDebuggerUrl": url}]))
            return None

        async def page(websocket):
            async for message in websocket:
                call = json.loads(message)
                self.methods.append(call["method"])
                result = {"data": PIXEL_PNG} if call["method"] == "Page.captureScreenshot" else {}
                await websocket.send(json.dumps({"id": call["id"], "result": result}))

        async with serve(page, "127.0.0.1", 0, process_request=http_json) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
            self._ready.set()
            await self._stop.wait()

    def __enter__(self) -> FakeDevTools:
        self._thread.start()
        assert self._ready.wait(10.0), "the fake DevTools server did not start"
        return self

    def __exit__(self, *exc) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10.0)


def test_screenshot_meshcat_opens_the_controls_and_writes_the_page_as_png(tmp_path):
    pytest.importorskip("websockets")
    out = tmp_path / "shot.png"
    with FakeDevTools() as browser:
        result = subprocess.run(
            [sys.executable, str(TOOLS / "screenshot_meshcat.py"), str(browser.port), str(out), "0"],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert result.returncode == 0, result.stderr
    assert browser.methods == ["Emulation.setDeviceMetricsOverride", "Runtime.evaluate", "Page.captureScreenshot"]
    assert out.read_bytes() == base64.b64decode(PIXEL_PNG)


@pytest.mark.slow
def test_search_rotation_gaits_ranks_a_tiny_search_and_writes_it_as_json(tmp_path):
    out = tmp_path / "search.json"
    argv = ["--gaits", "2", "--validate", "1", "--screen-s", "0.3", "--validate-s", "0.3", "--out", str(out)]
    result = subprocess.run(
        [sys.executable, str(TOOLS / "search_rotation_gaits.py"), *argv],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    found = json.loads(out.read_text())
    assert found["config"]["num_gaits"] == 2 and found["config"]["screen_s"] == 0.3
    assert len(found["ranked"]) >= 1 and "GaitConfig(" in found["ranked"][0]["literal"]
    assert f"wrote {out}" in result.stdout


def test_compare_run_signals_finds_identical_runs_identical_and_one_changed_bit(tmp_path):
    """Two runs of one seed are bit-identical (the planner's wall time aside); one changed
    number in one signal is reported, naming it."""
    from primpc_drake.cli import main

    for name in ("a", "b"):
        argv = ["sim", "hold", "--seconds", "0.1", "--samples", "8", "--quiet", "--no-plots", "--no-replay"]
        assert main([*argv, "--out", str(tmp_path / name)]) == 0
    tool = [sys.executable, str(TOOLS / "compare_run_signals.py"), str(tmp_path / "a"), str(tmp_path / "b")]
    same = subprocess.run(tool, capture_output=True, text=True, timeout=60)
    assert same.returncode == 0 and same.stdout.splitlines()[-1] == "bit-identical", same.stdout + same.stderr

    import numpy as np

    path = tmp_path / "b" / "signals.npz"
    with np.load(path) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays["command.data"][5, 3] = np.nextafter(arrays["command.data"][5, 3], np.inf)
    np.savez(path, **arrays)
    changed = subprocess.run(tool, capture_output=True, text=True, timeout=60)
    assert changed.returncode == 1 and changed.stdout.splitlines()[-1] == "different: command.data", changed.stdout
