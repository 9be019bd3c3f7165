"""Import pybullet without its "pybullet build time" banner, which would pollute CLI output.

The banner is printed by C stdio at import time and flushed whenever C decides, so standard output
and error are pointed at /dev/null during the import and C's buffer is flushed before it is restored.
"""
from __future__ import annotations

import ctypes
import os
import sys


def _quiet_import():
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        import pybullet
        try:
            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):
            pass
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
    return pybullet


p = _quiet_import()
