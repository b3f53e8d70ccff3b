#!/usr/bin/python3
"""Live dashboard of pendulum-lli in the browser: the pendulum and cart, θ/x/voltage strip charts,
the lease, watchdog/fault/limit flags and the daemon's statistics, and with --run-dir the learning
and inference curves of a training run (updating while it trains) beside the authors' curves.

    scripts/dashboard.py --endpoint tcp://127.0.0.1:10010 [--run-dir runs/demo] [--port 8765]

Prints the URL and serves until Ctrl-C. Bound to 127.0.0.1 unless --host says otherwise. Only the
standard library's HTTP server and Server-Sent Events, Debian's python3-zmq/python3-protobuf, and a
page of plain JavaScript drawing on canvases (scripts/dashboard/): no CDN, works offline. It only
observes: telemetry subscription, Hello and Stats requests, never the lease.
"""
import argparse
import csv
import json
import math
import os
import queue
import signal
import sys
import threading
import time
from collections import defaultdict, deque
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from paper_labels import paper_label
from pendulum_client import lli
from studies.results import PaperData, moving_average

STATIC = os.path.join(ROOT, "scripts", "dashboard")
PUSH_HZ = 25          # telemetry pushes per second to each page
MAX_SAMPLES = 100     # per push: the strip charts need no more (lockstep publishes ~10^4/s)
WINDOW = 30           # episodes in the learning curves' moving average


def fields(message):
    """A protobuf message's fields by name, as the schema has them (the generated descriptor)."""
    return {f.name: getattr(message, f.name) for f in message.DESCRIPTOR.fields}


def sample_of(obs):
    s = obs.state
    return {"seq": obs.sequence, "t": obs.timestamp_ns * 1e-9, "x": s.x, "xdot": s.xdot,
            "theta": s.theta, "thetadot": s.thetadot, "u": obs.applied_voltage,
            "flags": fields(obs.flags)}


def daemon_info(info):
    return {"backend": lli.lli_pb2.BackendKind.Name(info.backend).replace("BACKEND_KIND_", "").lower(),
            "mode": "lockstep" if info.mode == lli.lli_pb2.MODE_LOCKSTEP else "real time",
            "version": info.build_version, "dt": info.dt, "U": info.amplitude,
            "max_voltage": info.max_voltage, "soft_limit": info.soft_limit,
            "track_limit": info.track_limit if math.isfinite(info.track_limit) else None,
            "watchdog_ticks": info.watchdog_ticks, "lease_timeout_ms": info.lease_timeout_ms,
            "lease_held": info.lease_held_by_other, "telemetry": info.telemetry_endpoint,
            "pole_length": (info.model.g / info.model.omega ** 2) if info.model.omega > 0 else None}


class Hub:
    """The latest picture of everything; pages subscribe to its events."""

    def __init__(self):
        self._lock = threading.Lock()
        self._clients = []
        self.snapshot = {"info": None, "stats": None, "connected": False, "error": None, "run": None,
                         "paper": None, "latest": None}
        self.received = 0             # telemetry messages so far
        self.last_telemetry = 0.0     # time.monotonic() of the last one

    def subscribe(self):
        q = queue.Queue(maxsize=256)
        with self._lock:
            self._clients.append(q)
            initial = dict(self.snapshot)
        return q, initial

    def unsubscribe(self, q):
        with self._lock:
            if q in self._clients:
                self._clients.remove(q)

    def publish_samples(self, samples, received=None):
        """Telemetry (received: the count so far) or, with received None, an observed sample."""
        with self._lock:
            if received is not None:
                self.received = received
                self.last_telemetry = time.monotonic()
            self.snapshot["latest"] = samples[-1]
            received = self.received
        self.publish("telemetry", {"samples": samples, "received": received})

    def publish(self, event, data, keep=None):
        text = f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"
        with self._lock:
            if keep:
                self.snapshot[keep] = data
            for q in self._clients:
                try:
                    q.put_nowait(text)
                except queue.Full:
                    pass  # a stalled page loses frames, never the server's memory


class Telemetry(threading.Thread):
    """SUB to the daemon's telemetry; pushes batches of samples PUSH_HZ times a second."""

    def __init__(self, hub, endpoint, stop):
        super().__init__(daemon=True, name="telemetry")
        self.hub, self.endpoint, self.stop = hub, endpoint, stop

    def run(self):
        observer = lli.Observer(self.endpoint)
        batch = deque(maxlen=MAX_SAMPLES)
        received = 0
        last_push = time.monotonic()
        try:
            while not self.stop.is_set():
                obs = observer.next(timeout_ms=20)
                if obs is not None:
                    received += 1
                    batch.append(sample_of(obs))
                now = time.monotonic()
                if batch and now - last_push >= 1.0 / PUSH_HZ:
                    self.hub.publish_samples(list(batch), received)
                    batch.clear()
                    last_push = now
        finally:
            observer.close()


class DaemonPoller(threading.Thread):
    """Hello (who, how, lease) and Stats once a second; reconnects after a timeout."""

    def __init__(self, hub, endpoint, stop, period_s=1.0):
        super().__init__(daemon=True, name="daemon")
        self.hub, self.endpoint, self.stop, self.period = hub, endpoint, stop, period_s

    def run(self):
        client = lli.Client(self.endpoint, timeout_ms=1000, name="dashboard")
        try:
            while not self.stop.is_set():
                try:
                    info = daemon_info(client.hello())
                    self._observe_if_quiet(client)
                    s = client.stats()
                    stats = fields(s)
                    self.hub.publish("daemon", {"connected": True, "info": info, "stats": stats,
                                                "error": None}, keep="daemon")
                except lli.LliError as e:
                    self.hub.publish("daemon", {"connected": False, "info": None, "stats": None,
                                                "error": str(e)}, keep="daemon")
                    client.reconnect()
                self.stop.wait(self.period)
        finally:
            client.close()


    def _observe_if_quiet(self, client):
        """A lockstep daemon publishes only when stepped: show its current state anyway."""
        with self.hub._lock:
            latest = self.hub.snapshot["latest"]
        if latest is None or time.monotonic() - self.hub.last_telemetry > 2 * self.period:
            sample = sample_of(client.observe())
            if latest is None or sample["seq"] > latest["seq"]:
                self.hub.publish_samples([sample])


def paper_curves(study, value):
    """The authors' curves (data/paper/): 30-episode moving average of the normalised return
    against cumulative steps, and the inference score every 5000 steps."""
    run = PaperData().run(study, value, 1.0)
    learning = inference = []
    if run is not None:
        learning = [[int(s), round(v, 5)]
                    for s, v in zip(run.learning_steps, moving_average(run.learning_returns, WINDOW))]
        inference = [[t, round(sum(v) / len(v), 5)] for t, v in run.inference.items()]
    return {"label": paper_label(study, value), "learning": learning, "inference": inference}


def read_run(run_dir):
    """learning.csv / inference.csv of a pendulum-dqn or pendulum-qlearn run (rows may be
    appended while we read: a partial last line is ignored)."""
    def rows(name):
        path = os.path.join(run_dir, name)
        if not os.path.exists(path):
            return []
        with open(path, newline="") as f:
            text = f.read()
        lines = text.split("\n")
        if not text.endswith("\n"):
            lines = lines[:-1]  # being written
        out = []
        for r in csv.DictReader(lines):
            try:
                out.append({k: float(v) for k, v in r.items()})
            except (TypeError, ValueError):
                continue
        return out

    learning = rows("learning.csv")
    steps = [int(r["cumulative_steps"]) for r in learning]
    ma = moving_average([r["return"] for r in learning], WINDOW)
    scores = defaultdict(list)
    for r in rows("inference.csv"):
        scores[int(r["train_step"])].append(r["return"])
    ts = sorted(scores)
    return {"dir": run_dir, "episodes": len(learning), "steps": steps[-1] if steps else 0,
            "learning": [[s, round(v, 5)] for s, v in zip(steps, ma)],
            "inference": [[t, round(sum(scores[t]) / len(scores[t]), 5)] for t in ts],
            "best": max((sum(v) / len(v) for v in scores.values()), default=None)}


class RunWatcher(threading.Thread):
    def __init__(self, hub, run_dir, stop, period_s=1.0):
        super().__init__(daemon=True, name="run")
        self.hub, self.run_dir, self.stop, self.period = hub, run_dir, stop, period_s

    def run(self):
        seen = None
        while not self.stop.is_set():
            stamp = []
            for name in ("learning.csv", "inference.csv"):
                try:
                    st = os.stat(os.path.join(self.run_dir, name))
                    stamp.append((st.st_size, st.st_mtime_ns))
                except OSError:
                    stamp.append(None)
            if stamp != seen:
                seen = stamp
                self.hub.publish("run", read_run(self.run_dir), keep="run")
            self.stop.wait(self.period)


def make_handler(hub):
    files = {"/": ("index.html", "text/html; charset=utf-8"),
             "/dashboard.js": ("dashboard.js", "text/javascript; charset=utf-8"),
             "/dashboard.css": ("dashboard.css", "text/css; charset=utf-8")}

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, fmt, *args):
            pass

        def _send(self, code, body, ctype):
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self):
            path = self.path.split("?", 1)[0]
            if path in files:
                name, ctype = files[path]
                with open(os.path.join(STATIC, name), "rb") as f:
                    self._send(200, f.read(), ctype)
            elif path == "/api/state":
                with hub._lock:
                    body = json.dumps(hub.snapshot).encode()
                self._send(200, body, "application/json")
            elif path == "/events":
                self._events()
            else:
                self._send(404, b"not found\n", "text/plain")

        def _events(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.send_header("Connection", "close")
            self.end_headers()
            self.close_connection = True
            q, initial = hub.subscribe()
            try:
                for event in ("paper", "daemon", "run"):
                    if initial.get(event) is not None:
                        self.wfile.write(f"event: {event}\ndata: {json.dumps(initial[event])}\n\n".encode())
                if initial.get("latest") is not None:  # the state now, even if nothing moves
                    first = {"samples": [initial["latest"]], "received": hub.received}
                    self.wfile.write(f"event: telemetry\ndata: {json.dumps(first)}\n\n".encode())
                self.wfile.flush()
                while True:
                    try:
                        text = q.get(timeout=10)
                    except queue.Empty:
                        text = ": keep-alive\n\n"
                    self.wfile.write(text.encode())
                    self.wfile.flush()
            except (BrokenPipeError, ConnectionResetError, OSError):
                pass
            finally:
                hub.unsubscribe(q)

    return Handler


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                 epilog="example: scripts/dashboard.py --endpoint tcp://127.0.0.1:10010 "
                                        "--run-dir runs/demo")
    ap.add_argument("--endpoint", default="tcp://127.0.0.1:10010", help="the daemon's control endpoint")
    ap.add_argument("--telemetry", help="its telemetry endpoint (default: what the daemon reports)")
    ap.add_argument("--run-dir", help="a pendulum-dqn / pendulum-qlearn run folder to plot while it trains")
    ap.add_argument("--paper-study", default="tension-perf", help="the authors' study to plot beside it")
    ap.add_argument("--paper-value", help="its parameter value (default: the daemon's U)")
    ap.add_argument("--host", default="127.0.0.1", help="address to serve on (loopback: only this machine)")
    ap.add_argument("--port", type=int, default=8765, help="HTTP port (0: any free one)")
    ap.add_argument("--timeout-s", type=float, default=10.0, help="how long to wait for the daemon at start")
    a = ap.parse_args(argv)

    hub = Hub()
    stop = threading.Event()
    probe = lli.Client(a.endpoint, timeout_ms=int(a.timeout_s * 1000), name="dashboard")
    try:
        info = probe.hello()
    except lli.LliError as e:
        print(f"dashboard: {e}", file=sys.stderr)
        return 1
    finally:
        probe.close()
    telemetry = a.telemetry or info.telemetry_endpoint
    if telemetry.endswith(":*") or not telemetry:
        print(f"dashboard: the daemon reports telemetry at {telemetry!r}; pass --telemetry", file=sys.stderr)
        return 2
    value = a.paper_value if a.paper_value is not None else f"{info.amplitude:g}"
    paper = paper_curves(a.paper_study, value)
    if not paper["learning"]:
        print(f"dashboard: no authors' curve for {a.paper_study} = {value} in data/paper/ "
              "(e.g. --paper-value 12)", file=sys.stderr)
    hub.publish("paper", paper, keep="paper")
    if a.run_dir and not os.path.isdir(a.run_dir):
        os.makedirs(a.run_dir, exist_ok=True)  # a run about to start

    try:
        server = ThreadingHTTPServer((a.host, a.port), make_handler(hub))
    except OSError as e:
        print(f"dashboard: cannot serve on {a.host}:{a.port}: {e.strerror} (try --port 0)", file=sys.stderr)
        return 1
    server.daemon_threads = True
    threads = [Telemetry(hub, telemetry, stop), DaemonPoller(hub, a.endpoint, stop)]
    if a.run_dir:
        threads.append(RunWatcher(hub, a.run_dir, stop))
    for t in threads:
        t.start()
    host, port = server.server_address[:2]
    shown = f"[{host}]" if ":" in host else host
    print(f"dashboard of {a.endpoint} (telemetry {telemetry}): http://{shown}:{port}/", flush=True)
    if a.host not in ("127.0.0.1", "localhost", "::1"):
        print("dashboard: WARNING: served beyond this machine; it shows but never controls the pendulum",
              file=sys.stderr)

    def on_signal(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, on_signal)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        stop.set()
        server.server_close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
