#!/usr/bin/python3
"""echosliced's browser viewer (GET /) in headless Chromium, as a user opens it.

The real daemon runs in the background on a small render; Debian's chromium runs headless
under Debian's chromedriver, driven through the W3C WebDriver HTTP API by the client below
(Python's standard library only: urllib and json, no Selenium, no npm). Cases:

  frames      the page loads, #frame decodes the MJPEG stream at the rendered size, the frame
              count it shows advances, the pixels in #frame change as the synthetic sonar
              adds pings, the status line fills in; a checkbox, a drag and the wheel on the
              image and Reset view send the commands of the control spec with the page
              URL's token, answered ok; without the token the page shows the daemon's 401
  light-drag  on a finished survey (a static scene), dragging the light-tilt slider is
              answered ok by POST /control and the image afterwards differs from before
  ultrasound  the spine sweep replayed: the status line names ultrasound and the depth of
              its saturated near field left out, and gives the tracker's clock as seconds,
              not as a date; the colour scale is in intensity
  schools     synthetic sonar: the outline-threshold slider shows the threshold the data
              decided ("auto": -50 dB Sv), moving it sends outline.threshold and /status has
              it in force; the seabed style select offers its three styles

Exit status 0: passed; 1: failed (the screenshots and logs stay in the folder printed);
77: skipped, only because chromium or chromedriver is not installed (ctest SKIP_RETURN_CODE),
or, for the ultrasound case, the shared data folder is missing.
"""

import argparse
import base64
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import urllib.error
import urllib.request

SKIP = 77
ELEMENT = "element-6066-11e4-a52e-4f735466cecf"  # W3C WebDriver's web element reference key
WIDTH, HEIGHT = 160, 96


class Failure(Exception):
    pass


def eventually(what, probe, timeout_s, period_s=0.1):
    """probe() until it returns something truthy; generous deadlines, not sleeps, because
    the 2-core CI machine also runs llvmpipe and chromium."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        last = probe()
        if last:
            return last
        time.sleep(period_s)
    raise Failure(f"{what}: not within {timeout_s} s (last: {last!r})")


def http_json(method, url, body=None, timeout_s=30):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=timeout_s) as reply:
            return json.loads(reply.read() or b"null")
    except urllib.error.HTTPError as error:
        text = error.read().decode(errors="replace")
        raise Failure(f"{method} {url}: HTTP {error.code}: {text}") from None


class Daemon:
    """echosliced in the background, its output in a log file; the HTTP port from its
    status file, as in echosliced_http_test.cpp."""

    def __init__(self, echosliced, folder, extra):
        self.folder = folder
        self.log_path = os.path.join(folder, "echosliced.log")
        status_file = os.path.join(folder, "status.json")
        args = [echosliced,
                "--set", f"render.width={WIDTH}", "--set", f"render.height={HEIGHT}",
                "--set", "render.planes=32",
                "--set", "daemon.max_frame_rate_hz=4",
                "--set", "daemon.status_interval_s=0.2",
                "--set", "output.frame_file=",
                "--set", f"output.status_file={status_file}",
                "--set", "http.listen=127.0.0.1:0"] + extra
        self.log = open(self.log_path, "wb")
        self.process = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)

        def port():
            if self.process.poll() is not None:
                raise Failure(f"echosliced exited with {self.process.returncode}:\n{self.output()}")
            try:
                with open(status_file) as f:
                    url = json.load(f)["http"]["url"]
            except (OSError, ValueError, KeyError):
                return None
            match = re.fullmatch(r"http://127\.0\.0\.1:(\d+)/", url)
            return match and int(match.group(1))

        self.url = f"http://127.0.0.1:{eventually('echosliced serving HTTP', port, 30)}"

    def status(self):
        return http_json("GET", self.url + "/status")

    def output(self):
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()
        return self.process.returncode


class Browser:
    """Headless chromium through chromedriver's W3C WebDriver endpoints."""

    def __init__(self, chromium, chromedriver, folder):
        self.log_path = os.path.join(folder, "chromedriver.log")
        self.log = open(self.log_path, "wb")
        # --port=0: chromedriver takes a free IPv6 port and then the same number on IPv4,
        # which another program may hold ("IPv4 port not available. Exiting..."): a few
        # tries, each with a port of its own.
        for _ in range(5):
            self.process = subprocess.Popen([chromedriver, "--port=0"], stdout=self.log,
                                            stderr=subprocess.STDOUT)

            def port():
                with open(self.log_path, errors="replace") as f:
                    found = re.findall(r"started successfully on port (\d+)", f.read())
                if found:  # only the try that started says so: the others exit
                    return int(found[-1])
                return -1 if self.process.poll() is not None else None

            bound = eventually("chromedriver listening", port, 30)
            if bound > 0:
                break
        else:
            raise Failure(f"chromedriver did not start in 5 tries (see {self.log_path})")
        self.url = f"http://127.0.0.1:{bound}"
        args = ["--headless=new",
                "--no-sandbox",  # as root (CI containers) chromium refuses to start otherwise
                "--disable-gpu", "--disable-dev-shm-usage",  # containers: no GPU, small /dev/shm
                "--no-first-run", "--disable-extensions", "--window-size=900,800",
                f"--user-data-dir={os.path.join(folder, 'chromium-profile')}"]
        # eager: navigation returns at DOMContentLoaded; the page never finishes loading,
        # as its <img> is an endless MJPEG stream.
        capabilities = {"browserName": "chrome", "pageLoadStrategy": "eager",
                        "goog:chromeOptions": {"binary": chromium, "args": args}}
        self.session = None
        reply = self.call("POST", "/session", {"capabilities": {"alwaysMatch": capabilities}})
        self.session = reply["sessionId"]

    def call(self, method, path, body=None):
        base = f"{self.url}/session/{self.session}" if self.session else self.url
        # W3C WebDriver: a POST always carries a JSON object; every answer is {"value": …}.
        reply = http_json(method, base + path, (body or {}) if method == "POST" else None,
                          timeout_s=60)
        return reply["value"]

    def script(self, source, *args):
        return self.call("POST", "/execute/sync", {"script": source, "args": list(args)})

    def element(self, css):
        found = self.call("POST", "/element", {"using": "css selector", "value": css})
        return found[ELEMENT]

    def text(self, element_id):
        return self.script("return document.getElementById(arguments[0]).textContent;",
                           element_id)

    def screenshot(self, path):
        with open(path, "wb") as f:
            f.write(base64.b64decode(self.call("GET", "/screenshot")))
        return path

    def close(self):
        try:
            self.call("DELETE", "")
        except Exception:  # the browser may be gone already: what matters is the process
            pass
        self.process.terminate()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.log.close()


# #frame drawn into a canvas: its RGB bytes, as the browser decoded them (null until decoded).
GRAB_FRAME = """
const img = document.getElementById('frame');
if (img.naturalWidth === 0) return null;
const canvas = document.createElement('canvas');
canvas.width = img.naturalWidth;
canvas.height = img.naturalHeight;
const context = canvas.getContext('2d');
context.drawImage(img, 0, 0);
const rgba = context.getImageData(0, 0, canvas.width, canvas.height).data;
const rgb = [];
for (let i = 0; i < rgba.length; i += 4) rgb.push(rgba[i], rgba[i + 1], rgba[i + 2]);
return {width: canvas.width, height: canvas.height, rgb: rgb};
"""


# Watches the page's POST /control commands (the request still goes out unchanged): what the
# page sends is checked against the control spec, independently of what the daemon answers.
RECORD_COMMANDS = """
window.sentCommands = [];
const fetchOriginal = window.fetch;
window.fetch = function(url, options) {
  if (String(url).startsWith('/control')) {
    window.sentCommands.push({method: options.method, body: JSON.parse(options.body),
                              authorization: options.headers['Authorization'] || null});
  }
  return fetchOriginal.apply(this, arguments);
};
"""


def sent_commands(browser):
    return browser.script("return window.sentCommands;")


def grab(browser):
    frame = browser.script(GRAB_FRAME)
    if frame:
        frame["rgb"] = bytes(frame["rgb"])
        frame["hash"] = hashlib.sha256(frame["rgb"]).hexdigest()[:16]
    return frame


def difference(a, b):
    """Mean absolute difference over the RGB values (0–255), and the fraction of pixels one
    of whose channels differs by more than 8."""
    total = sum(abs(x - y) for x, y in zip(a["rgb"], b["rgb"]))
    pixels = len(a["rgb"]) // 3
    changed = sum(1 for i in range(0, 3 * pixels, 3)
                  if max(abs(a["rgb"][i + c] - b["rgb"][i + c]) for c in range(3)) > 8)
    return total / len(a["rgb"]), changed / pixels


def settled(browser, unlike, hold_s=1.0):
    """A probe for eventually(): the frame once it differs from `unlike` and has held still
    for hold_s (a drag sends several commands, each may make a frame; the last one counts)."""
    state = {"frame": None, "since": 0.0}

    def probe():
        frame = grab(browser)
        now = time.monotonic()
        if not frame or frame["hash"] == unlike["hash"]:
            state["frame"] = None
            return None
        if state["frame"] is None or frame["hash"] != state["frame"]["hash"]:
            state["frame"], state["since"] = frame, now
            return None
        return frame if now - state["since"] >= hold_s else None

    return probe


def frame_count(browser):
    text = browser.text("frame-count").strip()
    return int(text) if text.isdigit() else None


def open_viewer(browser, daemon, out, query=""):
    browser.call("POST", "/url", {"url": daemon.url + "/" + query})
    browser.script(RECORD_COMMANDS)
    frame = eventually("#frame showing a decoded MJPEG frame", lambda: grab(browser), 40)
    browser.screenshot(os.path.join(out, "loaded.png"))
    if (frame["width"], frame["height"]) != (WIDTH, HEIGHT):
        raise Failure(f"#frame is {frame['width']}×{frame['height']}, rendered {WIDTH}×{HEIGHT}")
    return frame


def control_reply(browser, after=0):
    """The page's account of its last POST /control once every command it sent is answered,
    nothing waits to be sent, and it has had more than `after` answers: (#control-reply,
    #control-error, the number of answers)."""
    reply = browser.text("control-reply")
    match = re.fullmatch(r"command (\d+): (HTTP \d+|no answer).*", reply)
    if not match or "sending" in reply or int(match.group(1)) <= after:
        return None
    if int(match.group(1)) != len(sent_commands(browser)):
        return None
    return reply, browser.text("control-error"), int(match.group(1))


TOKEN = "viewer-test-token-0123"  # http.control_token needs 16 characters or more


def case_frames(echosliced, chromium, chromedriver, out):
    # The synthetic sonar: 10 pings a second, forever; commands need the token.
    # A budget of 1 ms: every live frame is a reduced one, which the page must say.
    daemon = Daemon(echosliced, out, ["--set", f"http.control_token={TOKEN}",
                                      "--set", "daemon.frame_budget_ms=1"])
    browser = None
    try:
        browser = Browser(chromium, chromedriver, out)
        # The token in the page's URL goes with each command as a bearer token.
        first = open_viewer(browser, daemon, out, f"?token={TOKEN}")
        count = eventually("#frame-count showing /status frames.rendered",
                           lambda: frame_count(browser), 20)
        eventually(f"#frame-count advancing from {count}",
                   lambda: (frame_count(browser) or 0) >= count + 2, 30)
        # New pings make new frames; the stream shows them in the same <img>.
        later = eventually(f"#frame's pixels changing from {first['hash']}",
                           lambda: (lambda f: f if f and f["hash"] != first["hash"] else None)(
                               grab(browser)), 30, period_s=0.5)
        mean, large = difference(first, later)
        print(f"frames: #frame {first['hash']} -> {later['hash']}: mean |diff| {mean:.2f}, "
              f"{large:.1%} of pixels differ by > 8")
        browser.screenshot(os.path.join(out, "later.png"))
        status = eventually("#status filled in from /status", lambda: (
            lambda t: t if "frames/s" in t and "HTTP clients" in t else None)(
                browser.text("status")), 10)
        print(f"frames: #status: {status}")
        # Each part's X-Frame-Quality, in words: exact, or what the budget reduced.
        quality = eventually("#frame-quality filled in from X-Frame-Quality", lambda: (
            lambda t: t if t != "–" else None)(browser.text("frame-quality")), 10)
        if not re.fullmatch(r"reduced to hold 1 ms a frame: \d+ planes( at \d+ % of each "
                            r"side)? \(level \d+\); exact once the view is still", quality):
            raise Failure(f"#frame-quality {quality!r} is not what X-Frame-Quality says in words")
        print(f"frames: #frame-quality: {quality}")
        # The colour scale from /status "view": synthetic sonar is Sv in dB; the strip drawn.
        units = eventually("#colour-scale-units filled in from /status view", lambda: (
            lambda t: t if t else None)(browser.text("colour-scale-units")), 10)
        labels = (browser.text("colour-scale-lo"), browser.text("colour-scale-hi"))
        if units != "Sv dB" or not all(re.fullmatch(r"-?\d+ dB", t) for t in labels):
            raise Failure(f"colour scale: units {units!r}, labels {labels!r} (want Sv dB, "
                          "'-NN dB' at both ends)")
        # The canvas's distinct colours: a drawn strip has many, a blank one 1.
        colours = browser.script(
            "const c = document.getElementById('colour-scale-strip');"
            "const d = c.getContext('2d').getImageData(0, 0, c.width, 1).data;"
            "const seen = new Set();"
            "for (let i = 0; i < d.length; i += 4) seen.add(d[i] + ',' + d[i+1] + ',' + d[i+2]);"
            "return seen.size;")
        if colours < 16:
            raise Failure(f"colour scale: the strip has {colours} distinct colours (want ≥ 16)")
        print(f"frames: colour scale {labels[0]} … {labels[1]} {units}, {colours} colours")

        # A control reaches the daemon: a checkbox click makes the page POST /control and
        # show the answer, ok (with the settings version) and no error.
        browser.call("POST", f"/element/{browser.element('#toggle-grid')}/click", {})
        reply, error, answers = eventually("an answer to POST /control shown",
                                           lambda: control_reply(browser), 20)
        print(f"frames: after clicking #toggle-grid: {reply!r}, #control-error {error!r}")
        if not re.search(r"HTTP 200, settings version \d+$", reply) or error:
            raise Failure(f"#toggle-grid: {reply!r}, #control-error {error!r}: not ok")

        # The camera: a drag on the image (orbit), the wheel (zoom), the reset button; each
        # gets its command answered ok.
        image = {ELEMENT: browser.element("#frame")}
        drag = [{"type": "pointerMove", "origin": image, "x": 0, "y": 0},
                {"type": "pointerDown", "button": 0}]
        drag += [{"type": "pointerMove", "origin": "pointer", "x": 10, "y": 5, "duration": 50}] * 4
        drag.append({"type": "pointerUp", "button": 0})
        gestures = {
            "a drag on #frame": {"type": "pointer", "id": "mouse",
                                 "parameters": {"pointerType": "mouse"}, "actions": drag},
            "the wheel on #frame": {"type": "wheel", "id": "wheel", "actions": [
                {"type": "scroll", "origin": image, "x": 0, "y": 0, "deltaX": 0,
                 "deltaY": -120}]},
        }
        for what, source in gestures.items():
            browser.call("POST", "/actions", {"actions": [source]})
            reply, error, answers = eventually(f"an answer to POST /control after {what}",
                                               lambda: control_reply(browser, answers), 20)
            print(f"frames: after {what}: {reply!r}")
            if "HTTP 200" not in reply or error:
                raise Failure(f"{what}: {reply!r}, #control-error {error!r}: not ok")
        browser.call("POST", f"/element/{browser.element('#reset-view')}/click", {})
        reply, error, answers = eventually("an answer to POST /control after Reset view",
                                           lambda: control_reply(browser, answers), 20)
        print(f"frames: after Reset view: {reply!r}")
        if "HTTP 200" not in reply or error:
            raise Failure(f"Reset view: {reply!r}, #control-error {error!r}: not ok")

        # What went out, as the control spec says (docs/protocol.md, "Browser viewer").
        commands = sent_commands(browser)
        print(f"frames: commands sent: {json.dumps(commands)}")
        bodies = [c["body"] for c in commands]
        if any(c["method"] != "POST" or c["authorization"] != f"Bearer {TOKEN}"
               for c in commands):
            raise Failure(f"commands not all POST with 'Authorization: Bearer {TOKEN}'")
        if bodies[0] != {"set": {"measures.grid": True}}:
            raise Failure(f"#toggle-grid sent {bodies[0]}, not {{'set': {{'measures.grid': true}}}}")
        orbits = [b["camera"]["orbit_deg"] for b in bodies
                  if isinstance(b.get("camera"), dict) and "orbit_deg" in b["camera"]]
        azimuth, elevation = (sum(o[0] for o in orbits), sum(o[1] for o in orbits))
        # The drag moved 40 px right and 20 px down; 0.4° a pixel (viewer.js kOrbitDegPerPx).
        if not orbits or abs(azimuth - 16) > 0.01 or abs(elevation - 8) > 0.01:
            raise Failure(f"the drag sent orbits {orbits}: in all ({azimuth}, {elevation}), "
                          f"not (16, 8)")
        zooms = [b["camera"]["zoom"] for b in bodies
                 if isinstance(b.get("camera"), dict) and "zoom" in b["camera"]]
        if len(zooms) != 1 or not zooms[0] > 1:
            raise Failure(f"the wheel up sent zooms {zooms}, not one factor > 1 (closer)")
        if bodies[-1] != {"camera": "reset"}:
            raise Failure(f"Reset view sent {bodies[-1]}, not {{'camera': 'reset'}}")
        controls = daemon.status()["controls"]
        if controls.get("measures.grid") is not True or controls.get("camera") != "default":
            raise Failure(f"/status controls after the commands: measures.grid "
                          f"{controls.get('measures.grid')}, camera {controls.get('camera')} "
                          f"(not true, default)")

        # Without the token the daemon refuses (401), and the page says why.
        browser.call("POST", "/url", {"url": daemon.url + "/"})
        browser.script(RECORD_COMMANDS)
        eventually("the page without a token loaded", lambda: grab(browser), 40)
        browser.call("POST", f"/element/{browser.element('#toggle-outlines')}/click", {})
        reply, error, _ = eventually("an answer to POST /control without the token",
                                     lambda: control_reply(browser), 20)
        print(f"frames: without the token: {reply!r}, #control-error {error!r}")
        if "HTTP 401" not in reply or "token" not in error:
            raise Failure(f"without the token: {reply!r}, #control-error {error!r}: "
                          f"not a 401 naming the token")
    finally:
        if browser:
            browser.close()
        if daemon.stop() != 0:
            raise Failure(f"echosliced did not exit cleanly on SIGTERM:\n{daemon.output()}")


# What dragging the light must change, at least. The scene is static (a finished survey), so
# the frame before the drag is bit-identical from one grab to the next (checked below) and
# any difference is the re-render with the new light: two daemons rendering this survey at
# the same settings serve byte-identical JPEGs (llvmpipe and libjpeg-turbo are
# deterministic), so there is no encoder noise to allow for. Measured for tilt 25° → 74°
# (oiiotool --diff of /frame.jpg from two daemons, --set light.tilt=25 and =74): 4.1 % of
# the pixels differ by more than 8 levels in a channel, mean |diff| 0.74 levels per channel
# (the image is mostly black background: its mean is 9 levels). The bounds are a quarter of
# that, so that the drag landing a few degrees off, or a browser's JPEG decoder, do not fail
# the check, while a light that did not change the shading does.
MIN_MEAN_DIFF = 0.18
MIN_CHANGED = 0.01


def case_light_drag(echosliced, chromium, chromedriver, out):
    # 40 pings then the source finishes: no new scans, so no new frames but those a control
    # asks for.
    daemon = Daemon(echosliced, out, ["--source",
                                      '{type = "synthetic", count = 40, rate_hz = 40}'])
    browser = None
    try:
        eventually("the survey's 40 scans stored and the source finished", lambda: (
            lambda s: s["store"]["stored"] == 40 and not s["sources"][0]["running"])(
                daemon.status()), 30)
        rendered = eventually("a frame of the finished survey", lambda: (
            lambda s: s["frames"]["rendered"] if s["queue"]["queued"] == 0 else None)(
                daemon.status()), 30)
        browser = Browser(chromium, chromedriver, out)
        open_viewer(browser, daemon, out)
        # The last frame of the survey reached the page: the image holds still.
        eventually(f"#frame-count showing the last frame ({rendered})",
                   lambda: frame_count(browser) == daemon.status()["frames"]["rendered"], 20)
        before = grab(browser)
        time.sleep(1.0)  # a stillness check needs an interval: 4 frame periods at 4 Hz
        again = grab(browser)
        if again["hash"] != before["hash"]:
            raise Failure(f"the static scene's image changed without a control "
                          f"({before['hash']} -> {again['hash']}): the check below would "
                          f"not tell the light's change from another")
        browser.screenshot(os.path.join(out, "before-light-drag.png"))
        # A still scene's frame is the exact one (the budget refines it once nothing changes).
        eventually("#frame-quality saying the still frame is exact",
                   lambda: browser.text("frame-quality").startswith("exact"), 10)

        # A real pointer drag of the slider's thumb from its value to about 70°.
        slider = browser.element("#light-tilt")
        geometry = browser.script("""
            const s = document.getElementById('light-tilt');
            const r = s.getBoundingClientRect();
            return {width: r.width, value: Number(s.value), min: Number(s.min), max: Number(s.max)};
        """)
        to_x = lambda value: round((value - geometry["min"]) /
                                   (geometry["max"] - geometry["min"]) * geometry["width"]
                                   - geometry["width"] / 2)
        start, target = to_x(geometry["value"]), to_x(70)
        steps = [start + (target - start) * i // 8 for i in range(1, 9)]
        actions = [{"type": "pointerMove", "origin": {ELEMENT: slider}, "x": start, "y": 0},
                   {"type": "pointerDown", "button": 0}]
        actions += [{"type": "pointerMove", "origin": "pointer", "x": b - a, "y": 0,
                     "duration": 50} for a, b in zip([start] + steps[:-1], steps)]
        actions.append({"type": "pointerUp", "button": 0})
        browser.call("POST", "/actions", {"actions": [
            {"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
             "actions": actions}]})
        tilt = float(browser.script("return document.getElementById('light-tilt').value;"))
        print(f"light-drag: dragged #light-tilt from {geometry['value']} to {tilt}")
        if not 55 <= tilt <= 80:
            raise Failure(f"the drag left #light-tilt at {tilt}, not about 70")

        reply, error, _ = eventually("an answer to the light's POST /control shown",
                                     lambda: control_reply(browser), 20)
        print(f"light-drag: {reply!r}, #control-error {error!r}")
        last_tilt = [c["body"]["set"]["light.tilt"] for c in sent_commands(browser)
                     if "light.tilt" in c["body"].get("set", {})]
        print(f"light-drag: light.tilt values sent: {last_tilt}")
        if not last_tilt or last_tilt[-1] != tilt:
            raise Failure(f"the tilt commands sent {last_tilt}: the last is not the slider's {tilt}")
        if error or "HTTP 200" not in reply:
            raise Failure(f"POST /control did not take the light's tilt: {reply}: {error}")
        controls = daemon.status().get("controls", {})
        if controls.get("light.tilt") != tilt:
            raise Failure(f"/status controls light.tilt is {controls.get('light.tilt')}, "
                          f"the slider says {tilt}")

        after = eventually("#frame showing a re-render with the new light, held still",
                           settled(browser, before), 30, period_s=0.25)
        browser.screenshot(os.path.join(out, "after-light-drag.png"))
        mean, changed = difference(before, after)
        print(f"light-drag: #frame {before['hash']} -> {after['hash']}: mean |diff| {mean:.2f}, "
              f"{changed:.1%} of pixels differ by > 8 (need >= {MIN_MEAN_DIFF}, {MIN_CHANGED:.0%})")
        if mean < MIN_MEAN_DIFF or changed < MIN_CHANGED:
            raise Failure("the image after the light drag differs too little from before")
    finally:
        if browser:
            browser.close()
        if daemon.stop() != 0:
            raise Failure(f"echosliced did not exit cleanly on SIGTERM:\n{daemon.output()}")


def case_ultrasound(echosliced, chromium, chromedriver, out, shared_data):
    # The spine sweep replayed: the page says what it is and that its saturated near field is
    # left out — 141–176 rows of 0.079 mm by a measurement apart from the code
    # (near_field_test.cpp), so 11–14 mm — and its colour scale is in intensity (no dB).
    sweep = os.path.join(shared_data, "ultrasound", "SpinePhantomFreehand.igs.mha")
    device_set = os.path.join(shared_data, "ultrasound",
                              "PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml")
    if not os.path.exists(sweep):
        print(f"SKIPPED: no {sweep} (the shared data folder beside the repository)")
        return SKIP
    daemon = Daemon(echosliced, out, ["--source", f'{{type = "replay", path = "{sweep}", '
                                      f'calibration = "{device_set}", speed = 20}}'])
    browser = None
    try:
        eventually("the sweep's 21 scans stored", lambda: daemon.status()["store"]["stored"] == 21,
                   30)
        browser = Browser(chromium, chromedriver, out)
        open_viewer(browser, daemon, out)
        status = eventually("#status naming the modality and the near field", lambda: (
            lambda t: t if "ultrasound" in t and "mm of each scan left out" in t else None)(
                browser.text("status")), 20)
        print(f"ultrasound: #status: {status}")
        depth_mm = float(re.search(r"the first (\d+\.\d) mm of each scan left out", status).group(1))
        # The tracker's clock (seconds since it started: the sweep's last frame at 216.947 s)
        # is not a date.
        if "newest scan at 216.9 s (the source's clock)" not in status:
            raise Failure(f"#status: {status!r} (want the newest scan at 216.9 s, not a UTC time)")
        if not 11.0 <= depth_mm <= 14.2:
            raise Failure(f"#status says {depth_mm} mm left out (want 11–14.2 mm)")
        units = eventually("#colour-scale-units filled in from /status view", lambda: (
            lambda t: t if t else None)(browser.text("colour-scale-units")), 10)
        if units != "intensity":
            raise Failure(f"colour scale: units {units!r} (want intensity)")
    finally:
        if browser:
            browser.close()
        if daemon.stop() != 0:
            raise Failure(f"echosliced did not exit cleanly on SIGTERM:\n{daemon.output()}")


def case_schools(echosliced, chromium, chromedriver, out):
    # Threshold browsing from the browser: on synthetic sonar (Sv) the outline-threshold
    # slider shows the threshold the data decided where the controls say "auto" — -50 dB on
    # the -90…0 dB scale, 0.44 — and moving it sends outline.threshold, which /status then
    # reports in force (the controls and view.outline_threshold); the seabed select is there.
    daemon = Daemon(echosliced, out, ["--source",
                                      '{type = "synthetic", count = 40, rate_hz = 40}'])
    browser = None
    try:
        eventually("the survey's 40 scans stored and a frame", lambda: (
            lambda s: s["store"]["stored"] == 40 and s["frames"]["rendered"] >= 1
            and "view" in s)(daemon.status()), 30)
        browser = Browser(chromium, chromedriver, out)
        open_viewer(browser, daemon, out)
        shown = eventually("#outline-threshold showing the threshold in force", lambda: (
            lambda v: v if v and abs(float(v) - 0.44) < 0.006 else None)(browser.script(
                "return document.getElementById('outline-threshold').value;")), 20)
        print(f"schools: #outline-threshold shows {shown} (auto)")
        styles = browser.script("return Array.from(document.getElementById('seabed-style')"
                                ".options).map((o) => o.value);")
        if styles != ["seabed", "echo", "hidden"]:
            raise Failure(f"#seabed-style offers {styles}")
        browser.script(RECORD_COMMANDS)
        browser.script("""
            const s = document.getElementById('outline-threshold');
            s.value = '0.6';
            s.dispatchEvent(new Event('input'));""")
        bodies = eventually("the slider's command sent", lambda: (
            lambda b: b if b else None)(sent_commands(browser)), 20)
        if any(b["body"] != {"set": {"outline.threshold": 0.6}} for b in bodies):
            raise Failure(f"the slider sent {bodies}, not outline.threshold 0.6")
        status = eventually("/status with the new threshold in force", lambda: (
            lambda s: s if s["controls"].get("outline.threshold") == 0.6
            and abs(s.get("view", {}).get("outline_threshold", 0) - 0.6) < 1e-9 else None)(
                daemon.status()), 20)
        print(f"schools: /status outline.threshold {status['controls']['outline.threshold']}, "
              f"view.outline_threshold {status['view']['outline_threshold']}")
    finally:
        if browser:
            browser.close()
        if daemon.stop() != 0:
            raise Failure(f"echosliced did not exit cleanly on SIGTERM:\n{daemon.output()}")


CASES = {"frames": case_frames, "light-drag": case_light_drag, "ultrasound": case_ultrasound,
         "schools": case_schools}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--echosliced", required=True)
    parser.add_argument("--case", choices=CASES, required=True)
    parser.add_argument("--shared-data", help="../shared/data (the ultrasound case reads it)")
    options = parser.parse_args()

    chromium = os.environ.get("ECHOSLICE_CHROMIUM") or shutil.which("chromium")
    chromedriver = os.environ.get("ECHOSLICE_CHROMEDRIVER") or shutil.which("chromedriver")
    if not chromium or not chromedriver:
        missing = " and ".join(name for name, path in (("chromium", chromium),
                                                        ("chromedriver", chromedriver)) if not path)
        print(f"SKIPPED: {missing} not installed (Debian packages chromium and chromium-driver; "
              f"scripts/install-deps.sh installs them)")
        return SKIP

    out = tempfile.mkdtemp(prefix=f"echosliced_viewer_{options.case}_")
    started = time.monotonic()
    try:
        extra = (options.shared_data,) if options.case == "ultrasound" else ()
        if CASES[options.case](options.echosliced, chromium, chromedriver, out, *extra) == SKIP:
            return SKIP
    except Exception as failure:  # a Failure, or a broken browser or daemon: keep the evidence
        if not isinstance(failure, Failure):
            traceback.print_exc()
        print(f"FAILED: {failure}")
        print(f"screenshots and logs: {out}: {', '.join(sorted(os.listdir(out)))}")
        return 1
    print(f"passed in {time.monotonic() - started:.1f} s")
    shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
