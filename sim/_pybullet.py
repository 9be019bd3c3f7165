"""Import pybullet without its "pybullet build time" banner, which would pollute CLI output.

The banner is printed by C stdio at import time and flushed whenever C decides, so standard output
is pointed at /dev/null during the import and C's buffer is flushed before it is restored.
"""
from __future__ import annotations

import ctypes
import os
import sys


def _quiet_import():
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        import pybullet
        try:
            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):
            pass
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    return pybullet


p = _quiet_import()
