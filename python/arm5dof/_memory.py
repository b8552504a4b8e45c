"""The default memory budget: how much one result may take, by default.

It honours every limit the process runs under, not only the machine's free
memory: an allocation beyond the address-space limit (``ulimit -v``) or the
cgroup's ``memory.max`` fails or gets the process killed, whatever ``MemAvailable``
says. The budget is a fraction of the smallest room left:

* the machine: ``MemAvailable`` (``/proc/meminfo``), elsewhere
  ``os.sysconf("SC_AVPHYS_PAGES")``;
* the process's limits: ``RLIMIT_AS`` minus what it already maps (``VmSize``),
  ``RLIMIT_DATA`` minus its data segment (``VmData``);
* its cgroup and every ancestor: cgroup v2 ``memory.max`` minus
  ``memory.current``, cgroup v1 ``memory.limit_in_bytes`` minus
  ``memory.usage_in_bytes``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

__all__ = ["memory_budget", "MEMORY_FRACTION"]

#: Fraction of the room left that a single result may take by default.
MEMORY_FRACTION = 0.8
#: The budget when no limit or free memory is known.
FALLBACK = 4 << 30
#: cgroup v1 reports "no limit" as a huge number (2^63 rounded to pages).
_UNLIMITED = 1 << 60


def memory_budget() -> int:
    """The default budget in bytes for one result: 80 % of the memory this process
    can still get.

    The smallest room left by the machine's available memory (``MemAvailable``),
    the process's address-space and data limits (``RLIMIT_AS``, ``RLIMIT_DATA``,
    less what it already uses) and its cgroup's memory limit (v2 ``memory.max``,
    v1 ``memory.limit_in_bytes``, less the usage); 4 GiB when none is known.
    """
    rooms = [r for r in (_available(), _rlimit_room(), _cgroup_room()) if r is not None]
    return int(min(rooms) * MEMORY_FRACTION) if rooms else FALLBACK


def _read(path: str) -> str | None:
    try:
        with open(path) as fh:
            return fh.read()
    except (OSError, UnicodeDecodeError):
        return None


def _kib_field(text: str | None, field: str) -> int | None:
    """``field:  N kB`` of a ``/proc`` file, in bytes."""
    for line in (text or "").splitlines():
        if line.startswith(field + ":"):
            parts = line.split()
            if len(parts) >= 2 and parts[1].isdigit():
                return int(parts[1]) * 1024
    return None


def _available() -> int | None:
    """The machine's available memory."""
    avail = _kib_field(_read("/proc/meminfo"), "MemAvailable")
    if avail is not None:
        return avail
    try:
        pages, size = os.sysconf("SC_AVPHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def _rlimit_room(status: str | None = None) -> int | None:
    """What ``RLIMIT_AS`` and ``RLIMIT_DATA`` leave, from ``/proc/self/status``'s
    ``VmSize`` and ``VmData`` (``status``: that file's text, for tests)."""
    try:
        import resource
    except ImportError:  # not on Windows
        return None
    if status is None:
        status = _read("/proc/self/status")
    rooms = []
    for limit, used in (
        (resource.RLIMIT_AS, "VmSize"),
        (getattr(resource, "RLIMIT_DATA", None), "VmData"),
    ):
        if limit is None:
            continue
        soft = resource.getrlimit(limit)[0]
        if soft == resource.RLIM_INFINITY or soft < 0:
            continue
        rooms.append(max(0, soft - (_kib_field(status, used) or 0)))
    return min(rooms) if rooms else None


def _cgroup_room(proc: str = "/proc/self") -> int | None:
    """The least room left by the memory limits of the process's cgroups (v2 and
    v1) and their ancestors; ``proc`` is the ``/proc/<pid>`` directory (tests
    point it elsewhere)."""
    rooms = [limit - usage for limit, usage in _cgroup_limits(proc) if 0 < limit < _UNLIMITED]
    return max(0, min(rooms)) if rooms else None


def _cgroup_limits(proc: str) -> Iterator[tuple[int, int]]:
    """``(limit, usage)`` of every memory cgroup of the process, from its own up to
    its hierarchy's root."""
    mounts = _cgroup_mounts(_read(os.path.join(proc, "mountinfo")))
    for line in (_read(os.path.join(proc, "cgroup")) or "").splitlines():
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, path = parts
        if controllers == "":
            files, version = ("memory.max", "memory.current"), 2
        elif "memory" in controllers.split(","):
            files, version = ("memory.limit_in_bytes", "memory.usage_in_bytes"), 1
        else:
            continue
        for mount_root, mount_point in mounts.get(version, []):
            for d in _ancestors(mount_point, mount_root, path):
                limit, usage = (_number(_read(os.path.join(d, f))) for f in files)
                if limit is not None and usage is not None:
                    yield limit, usage


def _number(text: str | None) -> int | None:
    """An integer file's value; ``None`` for ``max`` or anything else."""
    t = (text or "").strip()
    return int(t) if t.isdigit() else None


def _cgroup_mounts(mountinfo: str | None) -> dict[int, list[tuple[str, str]]]:
    """``{version: [(root, mount point)]}`` of the mounted memory cgroup
    hierarchies (``/proc/self/mountinfo``: ``id parent dev root point opts ... -
    fstype source superopts``)."""
    out: dict[int, list[tuple[str, str]]] = {1: [], 2: []}
    for line in (mountinfo or "").splitlines():
        left, sep, right = line.partition(" - ")
        fields, tail = left.split(), right.split()
        if not sep or len(fields) < 5 or len(tail) < 3:
            continue
        if tail[0] == "cgroup2":
            out[2].append((fields[3], fields[4]))
        elif tail[0] == "cgroup" and "memory" in tail[2].split(","):
            out[1].append((fields[3], fields[4]))
    return out


def _ancestors(mount_point: str, mount_root: str, path: str) -> list[str]:
    """The directories of cgroup ``path`` and its ancestors under a hierarchy
    mounted at ``mount_point`` (whose root is ``mount_root``), deepest first: the
    mounted part of the path only (a container sees its own cgroup as the root)."""
    rel = os.path.relpath(path, mount_root) if path.startswith(mount_root) else "."
    parts = [] if rel == "." else [p for p in rel.split("/") if p and p != ".."]
    dirs = [os.path.join(mount_point, *parts[:k]) for k in range(len(parts), -1, -1)]
    return [d for d in dirs if os.path.isdir(d)]
