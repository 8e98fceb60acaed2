"""Child processes that die with the process that started them, even when it is killed with SIGKILL.

Linux's parent-death signal: each child asks the kernel, between ``fork`` and
``exec`` (``prctl(PR_SET_PDEATHSIG, SIGKILL)``), to be sent SIGKILL when its
parent ends, however it ends. The signal is SIGKILL, not SIGTERM: a node
stopped by SIGSTOP or stuck in a blocked call would keep a SIGTERM pending
and live on; SIGKILL ends it in every state. A killed recorder leaves its
bag readable up to the kill and ``python -m uvms_mission.bag recover``
completes it. The setting survives ``exec`` (the nodes' executables are not
set-user-ID) and is not inherited by a child's own children.

The kernel sends the signal when the *thread* that forked the child ends:
the runners start their nodes from their main thread, whose end is the
process's end.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
from typing import Any, Callable, Sequence

PR_SET_PDEATHSIG = 1            # linux/prctl.h
PARENT_DEATH_SIGNAL = signal.SIGKILL
_LIBC = ctypes.CDLL(None, use_errno=True)  # loaded here, not in the forked child


def _die_with(parent: int) -> Callable[[], None]:
    """The ``preexec_fn`` of a child of ``parent`` (its pid): set the parent-death signal; if the parent
    already ended between ``fork`` and this call (the child's parent is then another process), end now."""

    def preexec() -> None:
        if _LIBC.prctl(PR_SET_PDEATHSIG, int(PARENT_DEATH_SIGNAL), 0, 0, 0) != 0:
            error = ctypes.get_errno()
            raise OSError(error, f"prctl(PR_SET_PDEATHSIG): {os.strerror(error)}")
        if os.getppid() != parent:
            os.kill(os.getpid(), PARENT_DEATH_SIGNAL)

    return preexec


def spawn(command: Sequence[str], **options: Any) -> subprocess.Popen[Any]:
    """``subprocess.Popen(command, **options)`` of a child that receives SIGKILL when this process ends."""
    return subprocess.Popen(list(command), preexec_fn=_die_with(os.getpid()), **options)
