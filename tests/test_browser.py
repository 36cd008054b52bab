"""The project's web pages in a real browser: a run's report.html and a campaign's
summary.html, opened in headless Chromium (Debian's `chromium`, installed by
scripts/ensure-deps.sh).

Chromium is driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`: JSON
messages ending in a NUL byte on file descriptors 3 and 4), which needs no Python package:
no websocket client, no browser download. Each page must show every image (an <img> with
naturalWidth > 0, an inline <svg> with a size and content), the claims table, a screenshot
whose pixels vary (not a blank page), and no console error, uncaught exception or failed load.
"""
import base64
import json
import os
import select
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import pytest

from conftest import ROOT, sh

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

# A campaign of four short cases over two factors: pass rates, box plots per factor level
# and a heat map over the two.
CAMPAIGN = """\
base = "builtin:paper"

[experiment]
stop = 12.0

[design]
kind = "factorial"

[[factor]]
name = "seed"
network = "seed"
levels = [1, 2]

[[factor]]
name = "varsigma1"
start = "u*.varsigma1"
levels = [0.005, 0.02]
"""


class Chromium:
    """One headless Chromium and one page, over the DevTools protocol on a pipe."""

    def __init__(self, profile: Path):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def fds_3_and_4():
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-pipe",
             "--no-first-run", "--no-default-browser-check", "--hide-scrollbars",
             f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=fds_3_and_4)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events = []
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=True)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=1280, height=900,
                  deviceScaleFactor=1, mobile=False)

    def _read_message(self, timeout=60.0):
        while b"\0" not in self._buffer:
            # A browser that hangs fails the test instead of hanging the suite.
            ready, _, _ = select.select([self._from_browser], [], [], timeout)
            if not ready:
                raise RuntimeError(f"chromium sent nothing for {timeout} s")
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise RuntimeError(f"chromium closed the DevTools pipe (exit code {self.proc.poll()})")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method, session=False, **params):
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._read_message()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def wait_for(self, event):
        while True:
            message = self._read_message()
            if "method" in message:
                self.events.append(message)
                if message["method"] == event:
                    return message

    def open(self, url):
        self.events.clear()
        self.call("Page.navigate", session=True, url=url)
        self.wait_for("Page.loadEventFired")

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", session=True, expression=expression, returnByValue=True,
                           awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"]["value"]

    def problems(self):
        """Console errors, uncaught exceptions and failed loads seen since the last open()."""
        out = []
        for e in self.events:
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                out.append(f"exception: {p['exceptionDetails'].get('text')} "
                           f"{p['exceptionDetails'].get('exception', {}).get('description', '')}")
            elif e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console.error: " + " ".join(str(a.get("value", a.get("description")))
                                                        for a in p.get("args", [])))
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                out.append(f"log: {p['entry']['text']} {p['entry'].get('url', '')}")
        return out

    def screenshot(self):
        data = self.call("Page.captureScreenshot", session=True, format="png",
                         clip={"x": 0, "y": 0, "width": 1280, "height": 900, "scale": 0.25})["data"]
        return base64.b64decode(data)

    def close(self):
        try:
            self.call("Browser.close")
        except (RuntimeError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


def png_pixels(png: bytes):
    """(width, height, rows of RGBA/RGB bytes) of an 8-bit non-interlaced PNG (what Chromium writes)."""
    assert png[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        body = png[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0, f"unexpected PNG format {header}"
    bpp = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), width * bpp
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = previous[i]
            c = previous[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        previous = line
    return width, height, bpp, rows


IMAGES_JS = """(() => {
  const imgs = Array.from(document.images).map(i => ({src: i.currentSrc || i.src, complete: i.complete,
                                                       w: i.naturalWidth, h: i.naturalHeight}));
  // Inline figures: the outermost <svg> elements (not icons nested in another svg).
  const svgs = Array.from(document.querySelectorAll('svg')).filter(s => !s.parentElement.closest('svg'))
    .map(s => { const r = s.getBoundingClientRect();
                return {w: r.width, h: r.height, shapes: s.querySelectorAll('path,line,polyline,rect,circle,text').length}; });
  return {imgs, svgs};
})()"""

CLAIMS_JS = """(() => Array.from(document.querySelectorAll('table')).map(t =>
  Array.from(t.querySelectorAll('th')).map(h => h.textContent.trim().toLowerCase())))()"""


def check_page(browser, page: Path):
    browser.open(page.resolve().as_uri())
    found = browser.evaluate(IMAGES_JS)
    imgs, svgs = found["imgs"], found["svgs"]
    assert imgs or svgs, f"{page}: no image at all"
    broken = [i for i in imgs if not (i["complete"] and i["w"] > 0 and i["h"] > 0)]
    assert not broken, f"{page}: images that did not load: {broken}"
    empty = [s for s in svgs if not (s["w"] > 0 and s["h"] > 0 and s["shapes"] > 0)]
    assert not empty, f"{page}: inline figures without size or content: {empty}"
    headers = browser.evaluate(CLAIMS_JS)
    assert any(any("claim" in h for h in table) for table in headers), \
        f"{page}: no table with a claim column; table headers: {headers}"
    width, height, bpp, rows = png_pixels(browser.screenshot())
    pixels = [row[i:i + 3] for row in rows for i in range(0, len(row), bpp)]
    counts = {}
    for p in pixels:
        counts[p] = counts.get(p, 0) + 1
    background = max(counts.values())
    assert len(counts) >= 16 and len(pixels) - background >= 0.02 * len(pixels), \
        f"{page}: the screenshot is (nearly) blank: {len(counts)} colours, {len(pixels) - background} " \
        f"of {len(pixels)} pixels differ from the most common one"
    problems = browser.problems()
    assert not problems, f"{page}: {problems}"
    return len(imgs), len(svgs)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    # Not a skip: a suite that passes without looking at the pages would prove nothing.
    assert CHROMIUM is not None, ("chromium is not installed: run scripts/ensure-deps.sh (it installs Debian's "
                                  "chromium) or put chromium on PATH")
    b = Chromium(tmp_path_factory.mktemp("chromium-profile"))
    yield b
    b.close()


def test_run_report_shows_its_figures_and_claims_without_errors(orchestrator, browser, tmp_path):
    out = tmp_path / "run"
    sh([orchestrator, "run", "--stop", "12", "--out", out, "--quiet"])
    imgs, svgs = check_page(browser, out / "report.html")
    assert imgs + svgs >= 5, f"report.html shows only {imgs} images and {svgs} figures"


def test_campaign_summary_shows_its_figures_and_claims_without_errors(orchestrator, browser, tmp_path):
    campaign = tmp_path / "browser.toml"
    campaign.write_text(CAMPAIGN)
    out = tmp_path / "campaign"
    sh([orchestrator, "campaign", campaign, "--out", out, "--jobs", "2", "--quiet"], cwd=ROOT)
    imgs, svgs = check_page(browser, out / "summary.html")
    # a box plot per factor and key metric, and the heat map over the two factors
    assert imgs + svgs >= 3, f"summary.html shows only {imgs} images and {svgs} figures"


SVG = '<svg width="300" height="120"><rect width="300" height="120" fill="#2a8a2a"/><text x="10" y="60">fig</text></svg>'
TEXT = '<h1>A page with text</h1><p>' + 'Some words of a report. ' * 40 + '</p>'
CLAIMS = '<table><tr><th>Claim</th><th>Verdict</th></tr><tr><td>x</td><td>PASS</td></tr></table>'
BAD_PAGES = {
    "did not load": TEXT + CLAIMS + '<img src="missing.png">',
    "blank": CLAIMS + '<svg width="10" height="10"><rect width="1" height="1" fill="#fff"/></svg>',
    "console.error: boom": TEXT + CLAIMS + SVG + '<script>console.error("boom")</script>',
    "Uncaught TypeError": TEXT + CLAIMS + SVG + '<script>null.x</script>',
    "no table with a claim column": TEXT + SVG,
    "no image at all": TEXT + CLAIMS,
}


@pytest.mark.parametrize("expected", sorted(BAD_PAGES))
def test_the_page_check_fails_on_a_broken_page(browser, tmp_path, expected):
    """Each check fails on a page that breaks it (the checks are not vacuous)."""
    page = tmp_path / "broken.html"
    page.write_text(f"<!DOCTYPE html><html><body>{BAD_PAGES[expected]}</body></html>")
    with pytest.raises(AssertionError, match=expected):
        check_page(browser, page)
