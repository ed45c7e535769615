"""The memory a sweep may take, from what this process may actually still have.

Three limits can bind, whichever is lowest: the machine's free memory (`MemAvailable` in
/proc/meminfo), the process's cgroup (cgroup v2 `memory.max` minus `memory.current`; v1
`memory.limit_in_bytes` minus `memory.usage_in_bytes`), and the address space left under
RLIMIT_AS (`ulimit -v`) beyond what the process maps already (`VmSize`). The first two bound
resident memory, the last virtual memory: each sweep batch is sized so that both fit
(runner.sweep). Where a figure cannot be read (another OS), that limit is taken as absent.
"""

from __future__ import annotations

import math
import resource
from pathlib import Path

SHARE = 0.5
"""The part of the free memory a sweep's batches may take: the rest is for the process's own
growth (figures, tables, the Python heap) and for the machine's other work."""

THREAD_BYTES = 80e6
"""Address space a thread maps [B]: its stack (8 MB) and the malloc arena glibc reserves for it
(64 MB); under RLIMIT_AS a thread that cannot have them aborts the process."""


def _read_int(path: Path) -> int | None:
    try:
        text = path.read_text().split()[0]
    except (OSError, IndexError):
        return None
    return int(text) if text.isdigit() else None


def _meminfo_kb(key: str, path: Path = Path("/proc/meminfo")) -> int | None:
    try:
        for line in path.read_text().splitlines():
            if line.startswith(key + ":"):
                return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return None


def _status_kb(key: str) -> int | None:
    return _meminfo_kb(key, Path("/proc/self/status"))


def free_resident_bytes() -> float:
    """Resident memory this process may still take [B]: the least of MemAvailable and its
    cgroup's headroom (inf where neither can be read)."""
    free = math.inf
    avail = _meminfo_kb("MemAvailable")
    if avail is not None:
        free = avail * 1024.0
    for limit, usage in ((Path("/sys/fs/cgroup/memory.max"), Path("/sys/fs/cgroup/memory.current")),
                         (Path("/sys/fs/cgroup/memory/memory.limit_in_bytes"),
                          Path("/sys/fs/cgroup/memory/memory.usage_in_bytes"))):
        lim, use = _read_int(limit), _read_int(usage)
        if lim is not None and use is not None and lim < 1 << 60:  # v1 writes a huge number for no limit
            free = min(free, max(0.0, float(lim - use)))
    return free


def free_address_space_bytes() -> float:
    """Address space left under RLIMIT_AS [B] (inf when there is no such limit)."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return math.inf
    mapped = _status_kb("VmSize")
    return max(0.0, soft - (mapped or 0) * 1024.0)


__all__ = ["SHARE", "THREAD_BYTES", "free_address_space_bytes", "free_resident_bytes"]
