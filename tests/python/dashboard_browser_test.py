#!/usr/bin/python3
"""ctest: the dashboard in a real browser (headless Chromium through chromedriver + Selenium).

1. pendulum-lli serves the real-time twin (config/lli-sim-rt.yaml, free ports); a swing-up
   controller drives it through PendulumEnv; a short pendulum-dqn run trains into a run folder;
   scripts/dashboard.py serves both. The page must show the angle changing over time and equal
   to the telemetry (the readout and the pendulum drawn on the canvas), the daemon's statistics,
   and learning and inference curves with points that grow while the run trains. A screenshot
   is written.
2. pendulum-lli serves the simulated rig (config/lli-rig-sim.yaml with thin safety margins);
   the cart is driven into the hard limit, the rig backend latches a FAULT, and the page must show
   a fault: the FAULT flag lit red and the banner, which were not shown before.

Exit 77 (ctest SKIP_RETURN_CODE) with the reason when Chromium, chromedriver or Selenium is missing.

usage: dashboard_browser_test.py DAEMON DQN SOURCE_ROOT WORKDIR [--screenshot PNG]
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

from daemon import Daemon  # noqa: E402

import pendulum_lli as lli  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

SKIP = 77
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage", "--window-size=1280,900"]


def skip(reason):
    print(f"SKIP: {reason}")
    sys.exit(SKIP)


def browser(workdir):
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        skip("python3-selenium is not installed (scripts/bootstrap.sh installs it)")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_bin = shutil.which("chromedriver")
    if not chromium or not driver_bin:
        skip("chromium / chromium-driver are not installed (scripts/bootstrap.sh installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument("--user-data-dir=" + tempfile.mkdtemp(prefix="chromium-", dir=workdir))
    try:
        return webdriver.Chrome(service=Service(driver_bin), options=options)
    except Exception as e:  # noqa: BLE001 - whatever stops Chromium from starting here
        text = str(e)
        if "cannot open display" in text or "crashed" in text or "failed to start" in text.lower():
            skip(f"Chromium cannot run on this machine: {text.splitlines()[0]}")
        raise


class Dashboard:
    def __init__(self, source, endpoint, run_dir=None, cwd=None):
        args = ["/usr/bin/python3", os.path.join(source, "scripts", "dashboard.py"), "--endpoint", endpoint,
                "--port", "0"]
        if run_dir:
            args += ["--run-dir", run_dir]
        self.process = subprocess.Popen(args, stdout=subprocess.PIPE, text=True, cwd=cwd)
        line = self.process.stdout.readline()
        m = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
        if not m:
            self.stop()
            raise AssertionError(f"the dashboard printed no URL: {line!r}")
        self.url = m.group(1)

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
        return self.process.wait(timeout=20 * TIME_SCALE)


class Telemetry(threading.Thread):
    """What the daemon published: sequence -> theta."""

    def __init__(self, endpoint):
        super().__init__(daemon=True)
        self.theta = {}
        self.stop = threading.Event()
        self.observer = lli.Observer(endpoint)

    def run(self):
        while not self.stop.is_set():
            o = self.observer.next(timeout_ms=100)
            if o is not None:
                self.theta[o.sequence] = o.state.theta


class SwingUp(threading.Thread):
    """Bang-bang energy pumping with a centring term, over PendulumEnv, until stopped."""

    def __init__(self, endpoint):
        super().__init__(daemon=True)
        self.stop = threading.Event()
        self.endpoint = endpoint
        self.steps = 0
        self.error = None

    def run(self):
        try:
            with lli.PendulumEnv(self.endpoint, name="dashboard-test swing-up") as env:
                obs, _ = env.reset(seed=1)
                while not self.stop.is_set():
                    x, _, c, _, thetadot = obs
                    a = 0 if x > 0.12 else 2 if x < -0.12 else (0 if thetadot * c > 0 else 2)
                    obs, _, terminated, truncated, _ = env.step(a)
                    self.steps += 1
                    if terminated or truncated:
                        obs, _ = env.reset()
        except Exception as e:  # noqa: BLE001 - reported by the main thread
            self.error = e


def wrap_deg(d):
    w = (d + 180.0) % 360.0 - 180.0
    return 180.0 if w == -180.0 else w


# One animation frame after the page's own: the canvas and the readout show the same sample.
LOOK = """
const done = arguments[arguments.length - 1];
requestAnimationFrame(() => {
  const c = document.getElementById('scene');
  const img = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  const find = (r, g, b) => { let sx = 0, sy = 0, n = 0;
    for (let i = 0; i < img.length; i += 4)
      if (img[i] === r && img[i + 1] === g && img[i + 2] === b && img[i + 3] === 255) {
        const p = i / 4; sx += p % c.width; sy += Math.floor(p / c.width); n++; }
    return n ? [sx / n, sy / n, n] : null; };
  done({theta: document.getElementById('theta').textContent,
        seq: document.getElementById('sequence').textContent,
        bob: find(0xd6, 0x27, 0x28), pivot: find(0xff, 0x7f, 0x0e)});
});
"""


def text(driver, element_id):
    return driver.find_element("id", element_id).text


def wait_for(what, predicate, timeout_s):
    timeout_s *= TIME_SCALE  # under an emulator the daemon and the training are that much slower
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def count_color(driver, canvas_id, rgb):
    return driver.execute_script("""
      const c = document.getElementById(arguments[0]);
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4)
        if (Math.abs(d[i] - arguments[1]) < 8 && Math.abs(d[i+1] - arguments[2]) < 8 && Math.abs(d[i+2] - arguments[3]) < 8 && d[i+3] > 200) n++;
      return n;""", canvas_id, *rgb)


def live_part(args, driver):
    run_dir = os.path.join(args.work, "runs", "dqn-fast")
    shutil.rmtree(run_dir, ignore_errors=True)
    with Daemon(args.daemon, os.path.join(args.source, "config", "lli-sim-rt.yaml")) as d:
        swing = SwingUp(d.control)
        swing.start()
        telemetry = Telemetry(d.telemetry)
        telemetry.start()
        dash = Dashboard(args.source, d.control, os.path.join("runs", "dqn-fast"), cwd=args.work)
        train = None
        try:
            driver.get(dash.url)
            wait_for("live telemetry on the page", lambda: text(driver, "sequence") not in ("", "—"), 30)
            assert swing.error is None, swing.error

            # The angle shown changes over time and is the daemon's.
            looks = []
            for _ in range(12):
                looks.append(driver.execute_async_script(LOOK))
                time.sleep(0.25)
            time.sleep(0.5)  # our own subscriber has them all by now
            shown = set()
            for look in looks:
                seq = int(look["seq"])
                theta_text = float(look["theta"].rstrip("°"))
                assert seq in telemetry.theta, f"the page shows period {seq}, never published"
                truth = wrap_deg(math.degrees(telemetry.theta[seq]))
                assert abs(wrap_deg(theta_text - truth)) <= 0.051, (theta_text, truth, seq)
                assert look["bob"] and look["pivot"], f"no pendulum drawn: {look}"
                (bx, by, _), (px, py, _) = look["bob"], look["pivot"]
                drawn = math.degrees(math.atan2(bx - px, by - py))  # screen y grows downwards
                assert abs(wrap_deg(drawn - truth)) < 3.0, f"drawn at {drawn:.1f}°, telemetry {truth:.1f}°"
                shown.add(theta_text)
            assert len(shown) >= 6, f"the angle shown hardly changes: {sorted(shown)}"
            print(f"angle: {len(looks)} looks, {len(shown)} distinct values, readout and drawing = telemetry")

            wait_for("daemon statistics", lambda: text(driver, "stat-ticks") not in ("", "—"), 10)
            ticks0 = int(text(driver, "stat-ticks"))
            assert "real time" in text(driver, "daemon-line"), text(driver, "daemon-line")
            assert text(driver, "lease") == "held by a controller", text(driver, "lease")
            assert "lit" not in driver.find_element("id", "flag-fault_latched").get_attribute("class")

            # A short training run, started now: its curves must appear and grow.
            train = subprocess.Popen([args.dqn, "train", "--config", os.path.join(args.source, "config", "dqn-fast.yaml"),
                                      "--run-dir", run_dir, "--set", "dqn.total_timesteps=12000",
                                      "--set", "eval.every_steps=2000", "--set", "eval.episodes=2",
                                      "--set", "dqn.learning_starts=500"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
            counts = re.compile(r"learning: (\d+) episodes · inference: (\d+) evaluations")

            def curve_counts():
                m = counts.search(text(driver, "curve-counts"))
                return (int(m.group(1)), int(m.group(2))) if m else (0, 0)
            first = wait_for("a first inference point", lambda: curve_counts()[1] >= 1 and curve_counts(), 240)
            later = wait_for("the curves to grow while training", lambda: curve_counts()[1] > first[1] and curve_counts(), 240)
            blue = (0x19, 0x71, 0xc2)
            grey = (0x86, 0x8e, 0x96)
            for canvas in ("curve-learning", "curve-inference"):
                assert count_color(driver, canvas, blue) > 20, f"{canvas}: no run curve drawn"
                assert count_color(driver, canvas, grey) > 20, f"{canvas}: no authors' curve drawn"
            print(f"curves: {first} then {later} (episodes, evaluations) while training")
            assert int(text(driver, "stat-ticks")) > ticks0, "the daemon statistics do not update"
            train.wait(timeout=600 * TIME_SCALE)
            time.sleep(1.5)
            if args.screenshot:
                driver.save_screenshot(args.screenshot)
                print(f"screenshot: {args.screenshot}")
        finally:
            swing.stop.set()
            telemetry.stop.set()
            if train is not None and train.poll() is None:
                train.terminate()
                train.wait(timeout=30 * TIME_SCALE)
            assert dash.stop() == 0, "the dashboard did not stop cleanly on SIGTERM"
            swing.join(timeout=10 * TIME_SCALE)
        assert swing.error is None, swing.error
        assert swing.steps > 50, swing.steps
        assert train.returncode == 0, f"pendulum-dqn train exited with {train.returncode}"


def fault_part(args, driver):
    with Daemon(args.daemon, os.path.join(args.source, "config", "lli-rig-sim.yaml"),
                "rig.soft_margin=0.005", "soft_limit_m=0.365", log_level="off") as d:
        dash = Dashboard(args.source, d.control)
        try:
            c = lli.Client(d.control, timeout_ms=30000, name="dashboard-test driver")
            c.reset()
            c.step(action_index=1)
            driver.get(dash.url)
            wait_for("telemetry", lambda: text(driver, "sequence") not in ("", "—"), 30)
            fault_flag = driver.find_element("id", "flag-fault_latched")
            assert "lit" not in fault_flag.get_attribute("class"), "FAULT shown before any fault"
            assert not driver.find_element("id", "fault-banner").is_displayed()
            for _ in range(200):  # full voltage towards the end of the track
                o = c.step(action_index=2)
                if o.flags.fault_latched:
                    break
            assert o.flags.fault_latched, "the simulated rig did not latch a fault at its hard limit"
            wait_for("the fault on the page", lambda: "lit" in fault_flag.get_attribute("class"), 10)
            color = fault_flag.value_of_css_property("background-color")
            assert color in ("rgba(201, 42, 42, 1)", "rgb(201, 42, 42)"), color
            banner = driver.find_element("id", "fault-banner")
            assert banner.is_displayed() and "FAULT" in banner.text, banner.text
            print(f"fault: shown as '{banner.text}' with the FAULT flag {color}")
            c.close()
        finally:
            assert dash.stop() == 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("daemon")
    ap.add_argument("dqn")
    ap.add_argument("source")
    ap.add_argument("work")
    ap.add_argument("--screenshot")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    driver = browser(args.work)
    try:
        driver.set_script_timeout(10)
        live_part(args, driver)
        fault_part(args, driver)
    finally:
        driver.quit()
    print("dashboard browser test passed")


if __name__ == "__main__":
    main()
