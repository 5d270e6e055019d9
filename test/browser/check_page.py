#!/usr/bin/env python3
"""Renders a zbar report page in headless Chromium, as a person would see it, and checks it:
every image loaded (naturalWidth > 0), no console error (a missing figure is one: "Failed to
load resource"), no script exception, and a screenshot that is not blank.

Talks to Chromium over the DevTools protocol on --remote-debugging-pipe (file descriptors 3
and 4, JSON messages ended by NUL), so it needs nothing but Python and Chromium.

  check_page.py --chromium PATH --zbar PATH --kind study|calibration|estimate --work DIR

builds the page with the zbar binary first (a small study, a simulated calibration, or the estimate
of a short virtual-loader run), then
checks DIR/<kind>-report/index.html and saves DIR/<kind>-screenshot.png. Exit 0 passed, 1
failed, 77 skipped (no Chromium; CTest shows it as skipped with the reason).
"""
import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77


class Browser:
    def __init__(self, chromium, profile):
        cmd_r, self._cmd_w = os.pipe()  # we write, Chromium reads fd 3
        self._res_r, res_w = os.pipe()  # Chromium writes fd 4, we read

        def pipes_to_3_and_4():
            a, b = os.dup(cmd_r), os.dup(res_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [chromium, "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
                "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--user-data-dir=" + profile, "--window-size=1280,1600", "about:blank"]
        self._proc = subprocess.Popen(args, preexec_fn=pipes_to_3_and_4, close_fds=False,
                                      stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE)
        os.close(cmd_r)
        os.close(res_w)
        self._buf = b""
        self._next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self._buf:
            if time.monotonic() > deadline:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self._res_r, 1 << 20)
            if not chunk:
                err = self._proc.stderr.read().decode(errors="replace") if self._proc.stderr else ""
                raise RuntimeError("Chromium closed the DevTools pipe:\n" + err[-3000:])
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None, timeout=60.0):
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self._next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_for(self, method, session, timeout=60.0):
        deadline = time.monotonic() + timeout
        for i, e in enumerate(self.events):
            if e.get("method") == method and e.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            m = self._read_message(deadline)
            self.events.append(m)
            if m.get("method") == method and m.get("sessionId") == session:
                return self.events.pop()

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except Exception:
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()


# Decodes the screenshot with the browser's own PNG decoder (a canvas) and measures how much
# of it differs from its most common colour (the page background).
NOT_BLANK_JS = """
(async (data) => {
  const img = new Image();
  img.src = 'data:image/png;base64,' + data;
  await img.decode();
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const g = c.getContext('2d');
  g.drawImage(img, 0, 0);
  const px = g.getImageData(0, 0, c.width, c.height).data;
  const counts = new Map();
  for (let i = 0; i < px.length; i += 4) {
    const k = (px[i] >> 3) << 10 | (px[i + 1] >> 3) << 5 | (px[i + 2] >> 3);
    counts.set(k, (counts.get(k) || 0) + 1);
  }
  let top = 0;
  for (const v of counts.values()) top = Math.max(top, v);
  const total = px.length / 4;
  return {width: c.width, height: c.height, colours: counts.size, non_background: 1 - top / total};
})
"""


def console_problems(events, session):
    problems = []
    for e in events:
        if e.get("sessionId") != session:
            continue
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            problems.append("console." + p["type"] + ": " + " ".join(str(a.get("value", a.get("description", "")))
                                                                     for a in p.get("args", [])))
        elif m == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            problems.append("exception: " + d.get("text", "") + " " + str(d.get("exception", {}).get("description", "")))
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            en = p["entry"]
            problems.append(f"{en.get('source')}: {en.get('text')} {en.get('url', '')}")
    return problems


def check_page(chromium, page, screenshot_path):
    """Returns a list of failures (empty: passed) and prints what it saw."""
    failures = []
    profile = tempfile.mkdtemp(prefix="zbar-chromium-")
    browser = Browser(chromium, profile)
    try:
        target = browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = browser.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for m in ("Page.enable", "Runtime.enable", "Log.enable"):
            browser.call(m, session=session)
        url = "file://" + os.path.abspath(page)
        nav = browser.call("Page.navigate", {"url": url}, session=session)
        if nav.get("errorText"):
            return [f"navigation to {url} failed: {nav['errorText']}"]
        browser.wait_for("Page.loadEventFired", session)
        images = browser.call("Runtime.evaluate", {
            "expression": "Array.from(document.images).map(i => ({src: i.getAttribute('src'), "
                          "complete: i.complete, width: i.naturalWidth, height: i.naturalHeight}))",
            "returnByValue": True}, session=session)["result"]["value"]
        print(f"{page}: {len(images)} images")
        if not images:
            failures.append("the page shows no image at all")
        for im in images:
            if not (im["complete"] and im["width"] > 0 and im["height"] > 0):
                failures.append(f"image {im['src']} did not load (naturalWidth {im['width']})")
        shot = browser.call("Page.captureScreenshot", {"format": "png"}, session=session)["data"]
        with open(screenshot_path, "wb") as f:
            f.write(base64.b64decode(shot))
        stats = browser.call("Runtime.evaluate", {
            "expression": NOT_BLANK_JS + "(" + json.dumps(shot) + ")", "awaitPromise": True,
            "returnByValue": True}, session=session)["result"]["value"]
        print(f"screenshot {screenshot_path}: {stats['width']}x{stats['height']}, {stats['colours']} colours, "
              f"{100 * stats['non_background']:.1f}% not background")
        if stats["colours"] < 8 or stats["non_background"] < 0.02:
            failures.append(f"the screenshot is blank: {stats}")
        # Late messages (an image failing after load) arrive as events; collect what is queued.
        browser.call("Runtime.evaluate", {"expression": "1"}, session=session)
        failures += console_problems(browser.events, session)
    finally:
        browser.close()
        shutil.rmtree(profile, ignore_errors=True)
    return failures


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")


def build_report(zbar, kind, work):
    report = os.path.join(work, kind + "-report")
    shutil.rmtree(report, ignore_errors=True)
    if kind == "study":
        run([zbar, "study", "--samples", "300", "--plot-samples", "300", "--grid", "2x2", "--no-pdf",
             "--json", os.path.join(work, "study.json"), "--report", report])
    elif kind == "estimate":
        # A short virtual-loader run with truth (parked raise and lower), estimated with statics.
        scenario = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "runs",
                                "static-raise-lower.toml")
        log = os.path.join(work, "log.csv")
        run([zbar, "simulate-run", scenario, "--payload", "3945", "--seed", "1", "--out", log])
        run([zbar, "estimate", log, "--out", os.path.join(work, "est.csv"), "--json",
             os.path.join(work, "summary.json"), "--report", report, "--no-pdf"])
    else:
        m = os.path.join(work, "measurements.csv")
        run([zbar, "simulate-measurements", "--perturb-seed", "3", "--poses", "6", "--kinds", "point,angle",
             "--out", m])
        run([zbar, "calibrate", m, "--out", os.path.join(work, "as-built.toml"), "--json",
             os.path.join(work, "calibration.json"), "--report", report, "--no-pdf"])
    return os.path.join(report, "index.html")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--chromium", default="")
    ap.add_argument("--zbar")
    ap.add_argument("--kind", choices=["study", "calibration", "estimate"])
    ap.add_argument("--work", default=tempfile.gettempdir())
    ap.add_argument("--page", help="check this index.html instead of building one")
    a = ap.parse_args()
    chromium = a.chromium or shutil.which("chromium") or shutil.which("chromium-browser") or ""
    if not chromium or not os.access(chromium, os.X_OK):
        print("SKIPPED: Chromium is not installed (Debian: apt-get install chromium; scripts/install-deps "
              "installs it), so the report pages cannot be rendered in a browser")
        return SKIP
    os.makedirs(a.work, exist_ok=True)
    page = a.page or build_report(a.zbar, a.kind, a.work)
    shot = os.path.join(a.work, (a.kind or "page") + "-screenshot.png")
    failures = check_page(chromium, page, shot)
    for f in failures:
        print("FAILED: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
