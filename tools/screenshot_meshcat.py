"""Screenshot of a live Meshcat page with its controls open (how docs/live_meshcat.png was made):

    primpc sim rotation --meshcat --meshcat-port 7011 --seconds 40 --samples 64 --timing realtime \\
        --no-replay --no-plots --quiet --out /tmp/shot/run &
    chromium --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update \\
        --disable-sync --no-first-run --user-data-dir=$(mktemp -d) --remote-debugging-port=9231 \\
        http://localhost:7011 &
    python tools/screenshot_meshcat.py 9231 docs/live_meshcat.png 8

Chromium's own ``--screenshot`` cannot open Meshcat's collapsed controls, so this talks
to the page over the DevTools protocol: waits ``WAIT_S`` seconds, clicks "Open Controls",
captures 1280 x 800.
"""

from __future__ import annotations

import asyncio
import base64
import json
import sys
import time
import urllib.request

import websockets

OPEN_CONTROLS = (
    "(() => { const b = [...document.querySelectorAll('.close-button')];"
    " b.forEach(x => { if (x.textContent.includes('Open')) x.click(); }); return b.map(x => x.textContent); })()"
)


async def screenshot(port: int, out: str, wait_s: float) -> None:
    for _ in range(50):
        try:
            tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json"))
            break
        except OSError:
            time.sleep(0.2)
    else:
        raise SystemExit(f"no Chromium DevTools on port {port}")
    tab = next(t for t in tabs if t.get("type") == "page")
    async with websockets.connect(tab["webSocketDebuggerUrl"], max_size=None) as ws:
        counter = 0

        async def call(method: str, **params):
            nonlocal counter
            counter += 1
            await ws.send(json.dumps({"id": counter, "method": method, "params": params}))
            while True:
                message = json.loads(await ws.recv())
                if message.get("id") == counter:
                    return message.get("result")

        await call("Emulation.setDeviceMetricsOverride", width=1280, height=800, deviceScaleFactor=1, mobile=False)
        await asyncio.sleep(wait_s)
        await call("Runtime.evaluate", expression=OPEN_CONTROLS, returnByValue=True)
        await asyncio.sleep(1.5)
        shot = await call("Page.captureScreenshot", format="png")
        with open(out, "wb") as f:
            f.write(base64.b64decode(shot["data"]))


if __name__ == "__main__":
    asyncio.run(screenshot(int(sys.argv[1]), sys.argv[2], float(sys.argv[3])))
