#!/usr/bin/env python3
"""A screenshot of Rerun's web viewer showing a handctl recording, taken in
headless Chromium (docs/view.md; docs/figures/box-grasp-viewer.png is made by
this, and tests/python/test_view.py takes one in CI):

    .venv/bin/python scripts/view/screenshot.py --palette target/view/handctl \\
        scenarios/grasp/box-translation.toml docs/figures/box-grasp-viewer.png

It records the scenario with `handctl sim --rerun`, serves the recording and
the blueprint (scripts/view/blueprint.py) with `rerun --serve-web` on free
ports, opens the web viewer in Chromium (WebGL on SwiftShader, no GPU), and
takes the screenshot once the view has settled: two screenshots a second
apart that are the same, the playback paused at the last sample. It waits
as long as the page needs, up to --timeout, so a slow machine only makes it
slower. Needs rerun-sdk and playwright (tests/python/requirements-view.txt)
and Chromium (apt-get install -y chromium)."""

import argparse
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from blueprint import grasp_blueprint  # noqa: E402

#: Chromium without a GPU, on a machine with no network beyond loopback.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def record(handctl, scenario, recording):
    result = subprocess.run(
        [handctl, "sim", scenario, "--json", "--rerun", str(recording)], capture_output=True, text=True, timeout=600
    )
    if result.returncode not in (0, 1):
        raise RuntimeError(f"handctl sim failed: {result.stderr}")
    return result.stdout


def tracked_box_drawn(png):
    """True when the 3-D view (the left three fifths of the window) shows
    the tracked box's blue (80, 160, 255): at least 50 such pixels."""
    import io

    from PIL import Image

    image = Image.open(io.BytesIO(png)).convert("RGB")
    width, height = image.size
    view = image.crop((0, 60, width * 3 // 5, height * 3 // 4))
    data = view.tobytes()
    pixels = zip(data[0::3], data[1::3], data[2::3])
    blue = sum(1 for r, g, b in pixels if b > 200 and b - r > 60 and b - g > 20)
    return blue >= 50


class Server:
    """`rerun --serve-web` on free ports, serving `paths` (recordings,
    blueprints; none: only what SDKs stream to `grpc_url`), stopped on
    leaving the block."""

    def __init__(self, paths=(), timeout=60.0):
        self.rerun = shutil.which("rerun") or str(pathlib.Path(sys.executable).with_name("rerun"))
        self.grpc, self.web = free_port(), free_port()
        self.grpc_url = f"rerun+http://127.0.0.1:{self.grpc}/proxy"
        self.paths, self.timeout = [str(p) for p in paths], timeout

    def __enter__(self):
        self.home = tempfile.mkdtemp(prefix="handctl-rerun-home-")
        env = dict(os.environ, HOME=self.home, XDG_CONFIG_HOME=self.home, XDG_DATA_HOME=self.home)
        subprocess.run([self.rerun, "analytics", "disable"], env=env, capture_output=True, timeout=60)
        # A session of its own: pip's `rerun` is a launcher whose child is
        # the server, and both go when the group is stopped.
        self.process = subprocess.Popen(
            [self.rerun, "--serve-web", *self.paths, "--port", str(self.grpc), "--web-viewer-port", str(self.web)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        deadline = time.monotonic() + self.timeout
        for port in (self.web, self.grpc):
            while True:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    break
                except OSError:
                    if time.monotonic() > deadline or self.process.poll() is not None:
                        self.__exit__()
                        raise RuntimeError(f"rerun --serve-web did not start on ports {self.grpc}, {self.web}")
                    time.sleep(0.2)
        return self

    def __exit__(self, *exc):
        import signal

        # The whole group: the launcher and the server it started (the
        # server keeps nothing that a kill would lose).
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.process.wait(timeout=30)
        shutil.rmtree(self.home, ignore_errors=True)

    def viewer_url(self):
        """The web viewer's page, reading this server's stream (WebGL)."""
        return f"http://127.0.0.1:{self.web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{self.grpc}%2Fproxy&renderer=webgl"


def capture(server, out, timeout=180.0, size=(1400, 800), ready=None):
    """The web viewer of `server` in headless Chromium, its screenshot
    written to `out` once settled, and returned (PNG bytes). Settled:
    `ready` (a test of the PNG, if given) holds and the next screenshot, a
    second later, is the same."""
    from playwright.sync_api import sync_playwright

    deadline = time.monotonic() + timeout
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium(), headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            # Every page operation may take the whole capture's time:
            # Playwright's own 30 s is a wall-clock limit that a loaded
            # machine's software renderer can exceed on a single frame.
            page.set_default_timeout(timeout * 1000.0)
            page.goto(server.viewer_url())
            last = None
            while True:
                time.sleep(1.0)
                shot = page.screenshot()
                if shot == last and (ready is None or ready(shot)):
                    break
                if time.monotonic() > deadline:
                    raise RuntimeError(f"the viewer did not settle within {timeout} s")
                last = shot
        finally:
            browser.close()
    pathlib.Path(out).write_bytes(shot)
    return shot


def screenshot(recording, blueprint, out, timeout=180.0, size=(1400, 800), ready=None):
    """The settled web viewer's screenshot of `recording` laid out by
    `blueprint`, written to `out` and returned (PNG bytes)."""
    with Server([recording, blueprint]) as server:
        return capture(server, out, timeout=timeout, size=size, ready=ready)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("handctl", help="handctl built with the rerun feature (target/view/handctl)")
    parser.add_argument("scenario", help="a grasp scenario, e.g. scenarios/grasp/box-translation.toml")
    parser.add_argument("out", help="the PNG to write")
    parser.add_argument("--timeout", type=float, default=180.0, help="seconds the page may take to settle")
    parser.add_argument("--palette", action="store_true", help="write 256 colours, for docs/figures/")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        recording = pathlib.Path(scratch) / "run.rrd"
        blueprint = pathlib.Path(scratch) / "handctl.rbl"
        record(args.handctl, args.scenario, recording)
        grasp_blueprint(collapse_panels=True).save("handctl sim", blueprint)
        ready = tracked_box_drawn if "box" in pathlib.Path(args.scenario).name else None
        png = screenshot(recording, blueprint, args.out, timeout=args.timeout, ready=ready)
    if args.palette:
        import io

        from PIL import Image

        Image.open(io.BytesIO(png)).convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(
            args.out, optimize=True
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
