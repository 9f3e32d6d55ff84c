"""Fixtures of the Python module's tests (tests/python/test_module_*.py).

CTest runs each file with pytest (the tests named py_test_module_*), with
PYTHONPATH at BUILD/python and the binaries in the environment:
ROCTOMAP_BINARY (the roctomap command) and ROCTOMAP_DUMP_REFERENCE (writes
randomly initialised detector and fusion weights of the default
architectures). Under plain pytest without them, the tests skip.
"""
import os
import subprocess

import pytest

TINY_DAYS = ["01", "02"]


def _binary(var):
    path = os.environ.get(var, "")
    if not path or not os.path.isfile(path):
        pytest.skip(f"{var} is not set (run through ctest)")
    return path


@pytest.fixture(scope="session")
def roctomap_bin():
    return _binary("ROCTOMAP_BINARY")


@pytest.fixture(scope="session")
def run_cli(roctomap_bin):
    """Runs `roctomap ARGS` on one thread (as the module's tests run); returns the CompletedProcess."""

    def run(*args, check=True):
        r = subprocess.run([roctomap_bin, "--threads", "1", *args], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"roctomap {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def tiny(tmp_path_factory, run_cli):
    """A tiny simulated lot (2 days of 3 coarse scans), reference weights, their bundle."""
    d = tmp_path_factory.mktemp("tiny")
    run_cli("simulate", "--out", str(d / "data"), "--days", "2", "--scans-per-day", "3", "--azimuth-steps", "256",
            "--bev-days", "none")
    subprocess.run([_binary("ROCTOMAP_DUMP_REFERENCE"), "--out", str(d / "weights")], check=True,
                   capture_output=True)
    run_cli("export", "--detector", str(d / "weights" / "pointnet.h5"), "--fusion", str(d / "weights" / "lstm.h5"),
            "--out", str(d / "bundle.h5"))
    return {
        "dir": d,
        "data": str(d / "data"),
        "detector": str(d / "weights" / "pointnet.h5"),
        "fusion": str(d / "weights" / "lstm.h5"),
        "bundle": str(d / "bundle.h5"),
        "days": TINY_DAYS,
    }


@pytest.fixture(scope="session")
def rm():
    """The module, on one thread like the command line runs here (--threads 1)."""
    import roctomap

    roctomap.set_threads(1)
    return roctomap
