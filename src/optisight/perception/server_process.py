"""Start and stop a perception server as a child process (no torch in this process).

>>> # with ServerProcess(["--vlm", "none", "--detector", "ckpt/gdino"]) as server:
>>> #     HttpGrounder(url=server.url).detect(obs, ["doorway"])
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO

import httpx

from optisight.errors import ConfigError, RemoteUnavailable

logger = logging.getLogger(__name__)

_LAUNCH = "import sys; from optisight.cli.serve import main; sys.exit(main(sys.argv[1:]))"


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that was free on ``host`` a moment ago (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


class ServerProcess:
    """``optisight serve ARGS`` in a child process on a loopback port.

    Args:
        args: ``serve`` options (models, limits, ``--token`` ...) without ``--host``/``--port``.
        port: TCP port; ``None`` picks a free one.
        host: Bind address (loopback).
        startup_timeout_s: How long :meth:`start` waits for ``/health`` to answer 200.
        env: Extra environment variables for the child.
        python: The interpreter to run (default: this one).

    Attributes:
        url: ``http://host:port`` once started.
        log_path: File that collects the child's stdout and stderr.
    """

    def __init__(
        self,
        args: Sequence[str],
        port: int | None = None,
        host: str = "127.0.0.1",
        startup_timeout_s: float = 120.0,
        env: Mapping[str, str] | None = None,
        python: str | None = None,
    ) -> None:
        if any(a in ("--host", "--port") for a in args):
            raise ConfigError("pass host and port to ServerProcess, not inside args")
        self.args = list(args)
        self.host = host
        self.port = port if port is not None else free_port(host)
        self.url = f"http://{host}:{self.port}"
        self.startup_timeout_s = startup_timeout_s
        self.env = dict(env or {})
        self.python = python or sys.executable
        self.log_path: Path | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: IO[bytes] | None = None

    def start(self) -> ServerProcess:
        """Spawn the server and wait until ``/health`` answers (bounded).

        Raises:
            RemoteUnavailable: The child exited or did not become healthy in time (the message
                carries the end of its log).
        """
        if self._proc is not None:
            return self
        fd, name = tempfile.mkstemp(prefix="optisight-serve-", suffix=".log")
        self.log_path = Path(name)
        self._log = os.fdopen(fd, "wb")
        cmd = [
            self.python,
            "-c",
            _LAUNCH,
            *self.args,
            "--host",
            self.host,
            "--port",
            str(self.port),
        ]
        env = {**os.environ, **self.env}
        logger.info("starting perception server on %s", self.url)
        self._proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=env)
        deadline = time.monotonic() + self.startup_timeout_s
        with httpx.Client(timeout=2.0) as client:
            while time.monotonic() < deadline:
                code = self._proc.poll()
                if code is not None:
                    tail = self.log_tail()
                    self.close()
                    raise RemoteUnavailable(
                        f"perception server exited with code {code} during startup:\n{tail}"
                    )
                try:
                    if client.get(self.url + "/health").status_code == 200:
                        return self
                except httpx.HTTPError:
                    pass
                time.sleep(0.1)
        tail = self.log_tail()
        self.close()
        raise RemoteUnavailable(
            f"perception server did not answer /health within {self.startup_timeout_s} s:\n{tail}"
        )

    def log_tail(self, n_chars: int = 4000) -> str:
        """The last characters of the child's log."""
        if self._log is not None:
            self._log.flush()
        if self.log_path is None or not self.log_path.exists():
            return ""
        return self.log_path.read_text(errors="replace")[-n_chars:]

    @property
    def running(self) -> bool:
        """True while the child process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop the child: SIGTERM, then SIGKILL after ``timeout_s``. Idempotent."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=timeout_s)
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> ServerProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
