"""Load a page in Debian's headless Chromium over the DevTools protocol (``--remote-debugging-
pipe``: JSON messages ending in NUL on file descriptors 3 and 4, no network port) and report
what a person would see: console errors, uncaught exceptions, failed or non-local requests, the
DOM state after a readiness check, and a PNG screenshot.

Run as a script it screenshots a viewer page (the figure in docs/figures/ is made so)::

    python tests/reporting/chromium.py results/viewer/DESIGN.html OUT.png [--size 960 600]
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = (
    "--headless",
    "--no-sandbox",  # CI runs as root
    "--remote-debugging-pipe",
    "--use-angle=swiftshader",  # software WebGL: no GPU on CI
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-extensions",
    "--disable-background-networking",
    "--disable-component-update",
    "--host-resolver-rules=MAP * ~NOTFOUND",  # offline: any host lookup fails
)


@dataclass
class PageReport:
    """What loading a page produced."""

    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)
    ready: object = None
    screenshot: bytes = b""
    seconds: float = 0.0


class _Pipe:
    def __init__(self, process, write_fd: int, read_fd: int):
        self.process, self.write_fd, self.read_fd = process, write_fd, read_fd
        self.buffer, self.next_id, self.events = b"", 0, []

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self.read_fd, 1 << 20)
            if not chunk:
                raise RuntimeError(f"Chromium closed the pipe (exit {self.process.poll()})")
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, session: str | None = None, timeout: float = 60, **params):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self.write_fd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float = 60) -> dict:
        deadline = time.monotonic() + timeout
        for event in self.events:
            if event.get("method") == method:
                return event
        while True:
            event = self._read_message(deadline)
            self.events.append(event)
            if event.get("method") == method:
                return event


def _errors(events: list[dict]) -> tuple[list[str], list[str]]:
    """Console errors, exceptions and failed loads; URLs requested from the page."""
    errors, requests = [], []
    for e in events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = p["exceptionDetails"]
            errors.append(f"exception: {details.get('exception', {}).get('description', details)}")
        elif method == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
            errors.append("console: " + " ".join(str(a.get("value", a)) for a in p["args"]))
        elif method == "Log.entryAdded" and p["entry"]["level"] == "error":
            errors.append(f"log: {p['entry']['text']} {p['entry'].get('url', '')}")
        elif method == "Network.loadingFailed":
            errors.append(f"load failed: {p.get('errorText')}")
        elif method == "Network.requestWillBeSent":
            requests.append(p["request"]["url"])
    return errors, requests


def load_page(path: Path, ready_js: str, size=(1400, 800), timeout: float = 60) -> PageReport:
    """Open ``path`` and wait until the JavaScript expression ``ready_js`` (a promise or value)
    is truthy, then screenshot the viewport; ``timeout`` bounds every step (s)."""
    start = time.monotonic()
    to_browser_r, to_browser_w = os.pipe()
    from_browser_r, from_browser_w = os.pipe()
    profile = tempfile.mkdtemp(prefix="chromium-profile-")

    def child_fds():  # Chromium reads fd 3 and writes fd 4
        os.dup2(to_browser_r, 3)
        os.dup2(from_browser_w, 4)

    process = subprocess.Popen(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        pass_fds=(3, 4),  # kept open after child_fds moved the pipe ends there
        preexec_fn=child_fds,
    )
    os.close(to_browser_r)
    os.close(from_browser_w)
    pipe = _Pipe(process, to_browser_w, from_browser_r)
    report = PageReport()
    try:
        target = pipe.call("Target.createTarget", url="about:blank")["targetId"]
        session = pipe.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Runtime", "Log", "Page", "Network"):
            pipe.call(f"{domain}.enable", session)
        pipe.call(
            "Emulation.setDeviceMetricsOverride",
            session,
            width=size[0],
            height=size[1],
            deviceScaleFactor=1,
            mobile=False,
        )
        pipe.call("Page.navigate", session, url=path.resolve().as_uri())
        pipe.wait_for("Page.loadEventFired", timeout)
        result = pipe.call(
            "Runtime.evaluate",
            session,
            timeout=timeout,
            expression=ready_js,
            awaitPromise=True,
            returnByValue=True,
        )
        report.ready = result.get("result", {}).get("value")
        if "exceptionDetails" in result:
            report.errors.append(f"readiness check failed: {result['exceptionDetails']}")
        shot = pipe.call("Page.captureScreenshot", session, format="png", timeout=timeout)
        report.screenshot = base64.b64decode(shot["data"])
        report.errors[:0], report.requests = _errors(pipe.events)
    finally:
        with contextlib.suppress(RuntimeError, TimeoutError, OSError):  # then kill below
            pipe.call("Browser.close", timeout=10)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        os.close(to_browser_w)
        os.close(from_browser_r)
        shutil.rmtree(profile, ignore_errors=True)
    report.seconds = time.monotonic() - start
    return report


#: Resolves to true once a plotly page has drawn its WebGL scene (two animation frames after
#: the first canvas appears), to false after 30 s.
PLOT_DRAWN = """new Promise((resolve) => {
  const start = Date.now();
  (function poll() {
    const plot = document.querySelector('.js-plotly-plot');
    if (plot && plot._fullLayout && document.querySelector('.gl-container canvas')) {
      requestAnimationFrame(() => requestAnimationFrame(() => resolve(true)));
      return;
    }
    if (Date.now() - start > 30000) { resolve(false); return; }
    setTimeout(poll, 100);
  })();
})"""


def main(argv=None) -> int:
    """Screenshot a viewer page as a PNG; exit 1 (writing nothing) on a page error."""
    parser = argparse.ArgumentParser(description="Screenshot a page in headless Chromium.")
    parser.add_argument("page", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--size", type=int, nargs=2, default=(960, 600), metavar=("W", "H"))
    args = parser.parse_args(argv)
    if CHROMIUM is None:
        parser.error("no chromium (apt-get install chromium)")
    report = load_page(args.page, PLOT_DRAWN, tuple(args.size))
    if report.errors or report.ready is not True:
        print("\n".join(report.errors) or "the plot never drew")
        return 1
    args.out.write_bytes(report.screenshot)
    print(f"wrote {args.out} ({len(report.screenshot) // 1024} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
