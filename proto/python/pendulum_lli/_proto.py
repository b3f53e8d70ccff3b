"""Finds the generated protocol module pendulum/v1/lli_pb2.py, so that no PYTHONPATH is needed.

In order: an importable `pendulum.v1.lli_pb2` (PYTHONPATH set by hand or by a test); the build
folder, `$PENDULUM_BUILD_DIR/python` or `build/python` of this clone (every C++ build generates
it); else it is generated once from proto/pendulum/v1/lli.proto with `protoc` (Debian
protobuf-compiler) into a cache folder keyed by the schema's hash, so that a clone without a C++
build works too. If none of this is possible the ImportError says what to do.
"""
import hashlib
import importlib
import os
import shutil
import subprocess
import sys
import tempfile

_HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(_HERE, "..", "..", ".."))
SCHEMA_DIR = os.path.join(ROOT, "proto")
SCHEMA = os.path.join(SCHEMA_DIR, "pendulum", "v1", "lli.proto")


def _import_from(folder):
    if folder not in sys.path:
        sys.path.insert(0, folder)
    importlib.invalidate_caches()
    for name in [m for m in sys.modules if m == "pendulum" or m.startswith("pendulum.")]:
        # A failed earlier attempt may have cached an empty namespace package.
        if getattr(sys.modules[name], "__file__", None) is None:
            del sys.modules[name]
    return importlib.import_module("pendulum.v1.lli_pb2")


def _build_folders():
    folders = []
    if os.environ.get("PENDULUM_BUILD_DIR"):
        folders.append(os.path.join(os.path.abspath(os.environ["PENDULUM_BUILD_DIR"]), "python"))
    folders.append(os.path.join(ROOT, "build", "python"))
    return [f for f in folders if os.path.isfile(os.path.join(f, "pendulum", "v1", "lli_pb2.py"))]


def _cache_folder():
    with open(SCHEMA, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()[:16]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "pendulum-lli", "python-" + digest)


def _generate(folder):
    """protoc into a temporary folder, then one rename: a concurrent or interrupted run never
    leaves a half-written module behind."""
    protoc = shutil.which("protoc")
    if protoc is None:
        return False
    parent = os.path.dirname(folder)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=".gen-", dir=parent)
    try:
        subprocess.run([protoc, f"-I{SCHEMA_DIR}", f"--python_out={tmp}", SCHEMA], check=True,
                       capture_output=True, text=True)
        try:
            os.rename(tmp, folder)
        except OSError:
            if not os.path.isdir(folder):  # not a lost race with another process: a real error
                raise
        return True
    except subprocess.CalledProcessError as e:
        raise ImportError(f"protoc could not compile {SCHEMA}: {e.stderr.strip()}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def load():
    try:
        return importlib.import_module("pendulum.v1.lli_pb2")
    except ImportError:
        pass
    for folder in _build_folders():
        try:
            return _import_from(folder)
        except ImportError:
            continue
    if os.path.isfile(SCHEMA):
        folder = _cache_folder()
        if os.path.isfile(os.path.join(folder, "pendulum", "v1", "lli_pb2.py")) or _generate(folder):
            return _import_from(folder)
    hint = ("build the project (./scripts/bootstrap.sh, or cmake --build build --target "
            "pendulum_proto_python), install protoc (apt-get install protobuf-compiler), or put the "
            "folder holding pendulum/v1/lli_pb2.py on PYTHONPATH")
    if "pendulum" in sys.modules and getattr(sys.modules["pendulum"], "__file__", None):
        hint += (f"; note: another package named 'pendulum' is imported ({sys.modules['pendulum'].__file__}) "
                 "and hides the protocol's namespace package")
    raise ImportError("pendulum_lli: the generated protocol module pendulum.v1.lli_pb2 was not found "
                      f"(looked in $PENDULUM_BUILD_DIR/python and {os.path.join(ROOT, 'build', 'python')}): "
                      + hint)


lli_pb2 = load()
