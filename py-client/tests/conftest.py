"""Fixtures: an external ``sim-server`` process, started on a free loopback port.

The binary comes from ``$BINDING_AFFORDANCES_SIM_SERVER`` (set by
``scripts/check.sh``), else from the workspace's ``target/`` folders.
"""

from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "test-token-7f3a"


def _server_binary() -> Path:
    given = os.environ.get("BINDING_AFFORDANCES_SIM_SERVER")
    if given:
        path = Path(given)
        if not path.is_file():
            raise FileNotFoundError(f"BINDING_AFFORDANCES_SIM_SERVER={given}: no such file")
        return path
    for profile in ("release", "debug"):
        path = ROOT / "target" / profile / "sim-server"
        if path.is_file():
            return path
    pytest.skip("no sim-server binary: run `cargo build -p sim-server` or set BINDING_AFFORDANCES_SIM_SERVER")


def _discard(stream) -> None:
    for _ in stream:
        pass


@pytest.fixture(scope="session")
def external_server() -> Iterator[str]:
    """A ``sim-server --token …`` process; yields its URL."""
    proc = subprocess.Popen(
        [str(_server_binary()), "--listen", "127.0.0.1:0", "--token", TOKEN],
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "RUST_LOG": "info", "NO_COLOR": "1"},
    )
    url = None
    deadline = time.monotonic() + 30
    assert proc.stderr is not None
    lines = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"addr=(127\.0\.0\.1:\d+)", re.sub(r"\x1b\[[0-9;]*m", "", line))
        if m:
            url = f"http://{m.group(1)}"
            break
    if url is None:
        proc.kill()
        proc.wait(timeout=10)
        proc.stderr.close()
        raise RuntimeError("sim-server did not report its address:\n" + "".join(lines))
    # Keep reading its log, so a full pipe never stalls the server.
    drain = threading.Thread(target=_discard, args=(proc.stderr,), daemon=True)
    drain.start()
    try:
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        drain.join(timeout=10)
        proc.stderr.close()
