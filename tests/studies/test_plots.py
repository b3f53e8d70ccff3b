"""Trajectory pictures (Fig. 5 panels, GIF) and the live viewer, headless (matplotlib Agg)."""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
PY = sys.executable
BIN = Path(os.environ.get("PENDULUM_BIN_DIR", ROOT / "build" / "bin"))
PYDIR = os.environ.get("PENDULUM_PYTHON_DIR", str(ROOT / "build" / "python"))
PNG = b"\x89PNG\r\n\x1a\n"

HEADER = "episode_index,theta0,step,t,x,xdot,theta,thetadot,action,voltage,reward\n"


def synthetic(path: Path, episodes=2, steps=120):
    with open(path, "w") as f:
        f.write(HEADER)
        for k in range(episodes):
            for s in range(1, steps + 1):
                t = 0.05 * s
                th = 0.17 + 0.05 * s  # winds through hanging and upright: exercises the wraps
                th = math.atan2(math.sin(th), math.cos(th))
                a = s % 3
                f.write(f"{k},0.17,{s},{t},{0.1 * math.sin(t)},{0.1 * math.cos(t)},{th},1.0,{a},"
                        f"{12.0 * (a - 1)},{0.5 * (1 - math.cos(th))}\n")


class Trajectory(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="plots-test-"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def plot(self, *args):
        return subprocess.run([PY, str(ROOT / "scripts" / "plot_trajectory.py"), *args],
                              capture_output=True, text=True)

    def test_panels_and_gif_from_a_trajectory_file(self):
        csv = self.tmp / "traj.csv"
        synthetic(csv)
        r = self.plot(str(csv), "--episode", "1", "--out", str(self.tmp / "f.png"),
                      "--gif", str(self.tmp / "a.gif"), "--stride", "4")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual((self.tmp / "f.png").read_bytes()[:8], PNG)
        self.assertGreater((self.tmp / "f.png").stat().st_size, 20000)
        gif = (self.tmp / "a.gif").read_bytes()
        self.assertEqual(gif[:6], b"GIF89a")
        self.assertIn("(30 frames)", r.stdout)  # 120 steps, one frame in 4

    def test_bad_trajectory_files_are_reported_not_crashed_on(self):
        bad = self.tmp / "bad.csv"
        bad.write_text("episode_index,theta0,step\n0,0,1\n")
        r = self.plot(str(bad))
        self.assertEqual(r.returncode, 2)
        self.assertIn("missing column(s) t, x", r.stderr)
        csv = self.tmp / "traj.csv"
        synthetic(csv, episodes=1)
        r = self.plot(str(csv), "--episode", "5")
        self.assertEqual(r.returncode, 2)
        self.assertIn("no episode_index 5 (has 0)", r.stderr)
        r = self.plot(str(self.tmp / "nope.csv"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("nope.csv", r.stderr)

    def test_the_baselines_trajectory_output_plots(self):
        prog = BIN / "pendulum-baseline"
        if not prog.is_file():
            self.skipTest(f"{prog} is not built")
        csv = self.tmp / "base.csv"
        subprocess.run([str(prog), "eval", "--config", str(ROOT / "config" / "baseline.yaml"),
                        "--set", "eval.episodes=2", "--trajectory", str(csv)],
                       check=True, capture_output=True)
        header = csv.read_text().splitlines()[0] + "\n"
        self.assertEqual(header, HEADER)
        r = self.plot(str(csv), "--out", str(self.tmp / "b.png"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual((self.tmp / "b.png").read_bytes()[:8], PNG)


class RewardOverTime(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="reward-plot-test-"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def plot(self, *args):
        return subprocess.run([PY, str(ROOT / "scripts" / "plot_reward_over_time.py"), *args],
                              capture_output=True, text=True)

    def test_one_line_per_policy_with_its_normalised_return(self):
        a, b = self.tmp / "a.csv", self.tmp / "b.csv"
        synthetic(a, episodes=1)
        synthetic(b, episodes=2)
        out = self.tmp / "r.png"
        r = self.plot(f"12 V={a}", f"5.9 V={b}", "--out", str(out))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(out.read_bytes()[:8], PNG)
        self.assertGreater(out.stat().st_size, 20000)

    def test_bad_arguments_and_files_are_reported(self):
        a = self.tmp / "a.csv"
        synthetic(a, episodes=1)
        r = self.plot(str(a))
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected LABEL=TRAJECTORY.csv", r.stderr)
        r = self.plot(f"x={a}", "--episode", "3")
        self.assertEqual(r.returncode, 2)
        self.assertIn("no episode_index 3 (has 0)", r.stderr)
        r = self.plot(f"x={self.tmp / 'nope.csv'}")
        self.assertEqual(r.returncode, 2)
        self.assertIn("nope.csv", r.stderr)


class LiveViewer(unittest.TestCase):
    def test_renders_frames_from_telemetry_over_zeromq(self):
        sys.path.insert(0, PYDIR)
        try:
            from pendulum.v1 import lli_pb2
        except ImportError:
            self.fail(f"no generated pendulum/v1/lli_pb2.py under {PYDIR} (build target "
                      f"pendulum_proto_python)")
        import zmq
        tmp = Path(tempfile.mkdtemp(prefix="viewer-test-"))
        ctx = zmq.Context.instance()
        pub = ctx.socket(zmq.PUB)
        pub.setsockopt(zmq.LINGER, 0)
        port = pub.bind_to_random_port("tcp://127.0.0.1")
        viewer = subprocess.Popen(
            [PY, str(ROOT / "scripts" / "live_viewer.py"), "--endpoint", f"tcp://127.0.0.1:{port}",
             "--python-dir", PYDIR, "--png-dir", str(tmp), "--frames", "3", "--timeout", "15",
             "--fps", "50"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            seq, deadline = 0, time.monotonic() + 20 * TIME_SCALE
            while viewer.poll() is None and time.monotonic() < deadline:
                seq += 1
                env = lli_pb2.Envelope(protocol_version=lli_pb2.PROTOCOL_VERSION_1)
                o = env.observation
                o.sequence = seq
                o.timestamp_ns = seq * 50_000_000
                o.state.x = 0.1 * math.sin(0.05 * seq)
                o.state.theta = math.atan2(math.sin(0.1 * seq), math.cos(0.1 * seq))
                o.applied_voltage = 12.0
                pub.send(env.SerializeToString())
                if seq % 5 == 0:
                    pub.send(b"\xff\x00 not a protobuf")      # counted and ignored
                    pub.send(lli_pb2.Envelope(protocol_version=7).SerializeToString())
                time.sleep(0.01)
            out, err = viewer.communicate(timeout=10 * TIME_SCALE)
        finally:
            if viewer.poll() is None:
                viewer.kill()
            pub.close()
        self.assertEqual(viewer.returncode, 0, err)
        frames = sorted(tmp.glob("frame_*.png"))
        self.assertEqual(len(frames), 3)
        for f in frames:
            self.assertEqual(f.read_bytes()[:8], PNG)
        self.assertRegex(out, r"live_viewer: \d+ observations, \d+ missed, [1-9]\d* rejected, 3 frames")
        shutil.rmtree(tmp, ignore_errors=True)

    def test_gives_up_without_telemetry_when_asked(self):
        r = subprocess.run([PY, str(ROOT / "scripts" / "live_viewer.py"), "--endpoint",
                            "tcp://127.0.0.1:1", "--python-dir", PYDIR, "--png-dir",
                            tempfile.mkdtemp(prefix="viewer-test-"), "--timeout", "0.5"],
                           capture_output=True, text=True, timeout=30 * TIME_SCALE)
        self.assertEqual(r.returncode, 1)
        self.assertIn("no telemetry", r.stderr)


if __name__ == "__main__":
    unittest.main()
