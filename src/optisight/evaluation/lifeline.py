"""Worker processes that die with their parent.

After ``kill -9`` of ``optisight eval`` its pool workers would run on and write into the
episode folders of the next (resumed) run. :func:`die_with_parent`, called first thing in a
worker, asks Linux to send the worker ``SIGKILL`` when its parent dies
(``prctl(PR_SET_PDEATHSIG)`` through ctypes). Elsewhere, and as a belt to the braces, a daemon
thread polls the parent pid and exits the worker when the parent is gone.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import signal
import sys
import threading
import time

log = logging.getLogger(__name__)

PR_SET_PDEATHSIG = 1
"""``prctl`` option: the signal to receive when the parent dies (``linux/prctl.h``)."""

WATCHDOG_PERIOD_S = 0.5
"""How often the fallback watchdog checks the parent pid, in seconds."""


def _set_pdeathsig(sig: int) -> bool:
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def die_with_parent(parent_pid: int) -> None:
    """Make this process exit when ``parent_pid`` (its parent) exits.

    Args:
        parent_pid: The pid of the parent as the parent saw it (``os.getpid()`` there); if the
            parent is already gone when this runs, the process exits at once.
    """
    armed = _set_pdeathsig(signal.SIGKILL)
    if os.getppid() != parent_pid:  # the parent died before the prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="optisight-parent-watchdog", daemon=True).start()
    log.debug("worker %d bound to parent %d (pdeathsig %s)", os.getpid(), parent_pid, armed)
