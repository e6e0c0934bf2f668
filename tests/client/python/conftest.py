"""Fixtures of the Python client's tests: a grainflowd started from the build tree on a free loopback port,
with a temporary data directory and a bearer token, and a tiny D1 sweep run through it once per session.

Options (tests/client/CMakeLists.txt passes them): --grainflowd PATH, --packing-cache DIR, --openapi PATH."""
import os
import re
import secrets
import shutil
import subprocess
import tempfile
import threading
import time

import pytest

import grainflow

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

# tiny D1 runs to T = 4; T = 1 covers the start of the collapse and keeps each job to a few seconds
END_T = 1.0
RATIOS = [0.5, 1.0]  # the dashboard test's ratios too: their packings are shared through the packing cache


def pytest_addoption(parser):
    parser.addoption("--grainflowd", default=os.environ.get("GRAINFLOWD", ""), help="the daemon binary")
    parser.addoption("--packing-cache", default="", help="packing cache shared with the other tests")
    parser.addoption("--openapi", default=os.path.join(SOURCE_DIR, "api", "openapi.yaml"))


class DaemonProcess:
    def __init__(self, binary, data_dir, token_file, packing_cache):
        args = [binary, "--port", "0", "--data-dir", data_dir, "--token-file", token_file,
                "--workers", "2", "--threads-per-job", "1"]
        if packing_cache:
            args += ["--packing-cache", packing_cache]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.output = []
        deadline = time.monotonic() + 20
        self.port = None
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.output.append(line)
            m = re.search(r"listening on http://127\.0\.0\.1:(\d+)", line)
            if m:
                self.port = int(m.group(1))
                break
        if self.port is None:
            self.proc.kill()
            raise RuntimeError("grainflowd did not start:\n" + "".join(self.output))
        # keep draining its output so that it never blocks on a full pipe
        self._drain = threading.Thread(target=self._read_rest, daemon=True)
        self._drain.start()

    def _read_rest(self):
        for line in self.proc.stdout:
            self.output.append(line)

    @property
    def url(self):
        return f"http://127.0.0.1:{self.port}"

    def stop(self):
        self.proc.terminate()
        try:
            return self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


@pytest.fixture(scope="session")
def openapi_checker(pytestconfig):
    from openapi_check import OpenApiChecker
    return OpenApiChecker(pytestconfig.getoption("--openapi"))


@pytest.fixture(scope="session")
def daemon(pytestconfig):
    binary = pytestconfig.getoption("--grainflowd")
    if not binary or not os.access(binary, os.X_OK):
        pytest.fail(f"no grainflowd binary (--grainflowd or $GRAINFLOWD): {binary!r}")
    tmp = tempfile.mkdtemp(prefix="grainflow-pytest-")
    token = secrets.token_hex(16)
    token_file = os.path.join(tmp, "token")
    with open(token_file, "w") as f:
        f.write(token + "\n")
    os.chmod(token_file, 0o600)
    d = DaemonProcess(binary, os.path.join(tmp, "data"), token_file, pytestconfig.getoption("--packing-cache"))
    d.token = token
    d.data_dir = os.path.join(tmp, "data")
    yield d
    rc = d.stop()
    shutil.rmtree(tmp, ignore_errors=True)
    assert rc == 0, "grainflowd did not stop cleanly:\n" + "".join(d.output)


@pytest.fixture(scope="session")
def client(daemon, openapi_checker):
    """A client whose every answer is checked against the response schemas of api/openapi.yaml."""
    c = grainflow.Client(daemon.url, token=daemon.token, timeout=30)
    c.on_response = openapi_checker.check_response
    return c


@pytest.fixture(scope="session")
def tiny_sweep(client):
    """A tiny two-ratio D1 sweep, submitted and waited for once: (sweep answer, final sweep state, seconds)."""
    start = time.monotonic()
    created = client.sweep("D1", RATIOS, resolution="tiny", set={"numerics.end_T": END_T})
    final = client.wait(created["id"], timeout=300, poll_interval=0.5, progress=False)
    return created, final, time.monotonic() - start
