"""Daemons for the tests: each test gets `usmd --instance <unique>` on the
simulated motor, stopped at the end and checked to have left no shared
memory behind (as the Rust end-to-end tests check)."""

from __future__ import annotations

import gc
import itertools
import os
import signal
import socket
import subprocess
import time
import uuid
from pathlib import Path

import pytest

import usm

REPO = Path(__file__).resolve().parents[3]
_NEXT = itertools.count()

# How long a daemon may take to start serving, or to stop, on a busy VM.
START_LIMIT_S = 20.0
STOP_LIMIT_S = 10.0


def usmd_path() -> str:
    """The usmd to run: $USMD, or the workspace's debug build."""
    return os.environ.get("USMD") or str(REPO / "target" / "debug" / "usmd")


def usmctl_path() -> str:
    return os.environ.get("USMCTL") or str(REPO / "target" / "debug" / "usmctl")


def gateway_path() -> str:
    return os.environ.get("USM_GATEWAY") or str(REPO / "target" / "debug" / "usm-gateway")


def unique_instance(tag: str) -> str:
    # The pid alone may be reused after a killed run: a random part too.
    name = f"py{tag}-{os.getpid()}-{next(_NEXT)}-{uuid.uuid4().hex[:6]}"
    assert len(name) <= 32, name
    return name


def leftovers(instance: str) -> list[str]:
    """Shared-memory files and the instance directory a stopped daemon left."""
    found = []
    prefix = f"usm_{instance}_"
    for directory in ("/dev/shm", "/tmp/iceoryx2"):
        for root, dirs, files in os.walk(directory):
            found += [os.path.join(root, n) for n in dirs + files if n.startswith(prefix)]
    for base in ("/run/usm", f"/tmp/usm-{os.getuid()}"):
        if os.path.exists(os.path.join(base, instance)):
            found.append(os.path.join(base, instance))
    return found


def stop_process(process: subprocess.Popen, signal_number: int) -> int:
    """Sends the signal, waits up to STOP_LIMIT_S (then kills); the exit code."""
    if process.poll() is None:
        process.send_signal(signal_number)
        try:
            process.wait(STOP_LIMIT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(STOP_LIMIT_S)
    return process.returncode


class Daemon:
    """A running usmd on its own instance."""

    def __init__(self, tag: str, extra: list[str] | None = None, config: str | None = None,
                 tmp_path: Path | None = None) -> None:
        self.instance = unique_instance(tag)
        args = [usmd_path(), "--instance", self.instance]
        if config is not None:
            assert tmp_path is not None
            path = tmp_path / f"{self.instance}.toml"
            path.write_text(config)
            args += ["--config", str(path)]
        args += extra or []
        env = {k: v for k, v in os.environ.items() if k != "USM_INSTANCE"}
        self.log = (tmp_path or Path("/tmp")) / f"usmd-{self.instance}.log"
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(args, stdin=subprocess.DEVNULL,
                                            stdout=subprocess.DEVNULL, stderr=log, env=env)
        deadline = time.monotonic() + START_LIMIT_S
        while True:
            try:
                usm.Axis(self.instance).state()
                return
            except usm.UsmError:
                if self.process.poll() is not None or time.monotonic() > deadline:
                    self.stop()
                    raise RuntimeError(f"usmd did not start serving: {self.log.read_text()}")
                time.sleep(0.05)

    def stop(self) -> None:
        stop_process(self.process, signal.SIGTERM)


@pytest.fixture
def daemon(request, tmp_path):
    """The instance name of a fresh usmd on the simulated motor."""
    started = Daemon(request.node.name[5:9].replace("_", ""), tmp_path=tmp_path)
    yield started.instance
    started.stop()
    gc.collect()  # an Axis the test dropped closes its node now
    assert leftovers(started.instance) == []


@pytest.fixture
def start_daemon(tmp_path):
    """Starts daemons with a configuration (`start_daemon(config="...")`)."""
    started: list[Daemon] = []

    def start(config: str | None = None, extra: list[str] | None = None) -> Daemon:
        d = Daemon("cfg", extra=extra, config=config, tmp_path=tmp_path)
        started.append(d)
        return d

    yield start
    for d in started:
        d.stop()
        gc.collect()
        assert leftovers(d.instance) == []


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Gateway:
    """A usm-gateway on a loopback port of its own, serving one instance."""

    def __init__(self, instance: str, tmp_path: Path) -> None:
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.host = unique_instance("gw")
        self.log = tmp_path / f"gateway-{self.host}.log"
        args = [gateway_path(), "--listen", self.endpoint, "--host", self.host,
                "--instance", instance]
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(args, stdin=subprocess.DEVNULL,
                                            stdout=subprocess.DEVNULL, stderr=log)
        deadline = time.monotonic() + START_LIMIT_S
        while f"serving instance '{instance}'" not in self.log.read_text():
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"usm-gateway did not serve: {self.log.read_text()}")
            time.sleep(0.05)

    def stop(self) -> None:
        stop_process(self.process, signal.SIGTERM)


@pytest.fixture
def gateway(daemon, tmp_path):
    """(instance, endpoint): a fresh daemon behind a usm-gateway of its own."""
    started = Gateway(daemon, tmp_path)
    yield daemon, started.endpoint
    started.stop()
