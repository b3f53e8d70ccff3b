"""The Python client of pendulum-lli (proto/python/pendulum_lli) for the scripts of this folder.

`from pendulum_client import lli` gives the package as installed or on PYTHONPATH when it is
importable, else this clone's proto/python: the one place in scripts/ that adds to sys.path, for
a clone whose client is not installed.
"""
import os
import sys

try:
    import pendulum_lli as lli
except ModuleNotFoundError as e:
    if e.name != "pendulum_lli":
        raise
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "proto", "python"))
    import pendulum_lli as lli

__all__ = ["lli"]
