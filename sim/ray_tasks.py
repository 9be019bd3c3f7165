"""Run independent tasks as Ray tasks, for the commands that take ``--ray ADDR`` (datagen, eval missions).

One place for starting or joining a cluster (``"local"`` starts a private one with ``workers`` CPUs and
this checkout on its PYTHONPATH), turning Ray's many start-up exceptions into one clear error, and
cancelling what is still pending when the caller stops early.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Iterable, Iterator

from agent.errors import BehavenavError


def ray_results(fn: Callable, calls: Iterable[tuple], workers: int, address: str, retries: int = 1) -> Iterator:
    """Yield ``fn(*args)`` for every ``args`` in ``calls``, in the order they finish."""
    try:
        import ray
    except ImportError:
        raise BehavenavError("--ray needs Ray: pip install ray") from None
    repo = os.pathsep.join(filter(None, [str(Path(__file__).resolve().parents[1]), os.environ.get("PYTHONPATH")]))
    local = address == "local"
    started = not ray.is_initialized()
    if started:
        try:
            ray.init(address=None if local else address, num_cpus=workers if local else None,
                     include_dashboard=False, log_to_driver=False,
                     runtime_env={"env_vars": {"PYTHONPATH": repo}} if local else None)
        except Exception as exc:          # Ray raises ConnectionError, ValueError, RuntimeError ...
            raise BehavenavError(f"cannot start/connect Ray at {address!r}: {exc}".splitlines()[0]) from None
    remote = ray.remote(num_cpus=1, max_retries=retries)(fn)
    pending = [remote.remote(*args) for args in calls]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
