"""The reaper of a local Ray instance: a small process, its code held in a string (it
must run without the suite), that kills the Ray processes the driver started once the
driver is gone, however it ended (read from ``/proc``)."""

from __future__ import annotations

import os
import subprocess
import sys

_REAPER = r"""
import os, signal, sys
def stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
roots = [a.split(":") for a in sys.argv[1:]]
sys.stdin.buffer.read()  # returns at EOF: the driver closed the pipe or died
tree = {}
for name in os.listdir("/proc"):
    fields = stat(name) if name.isdigit() else None
    if fields:
        tree.setdefault(int(fields[1]), []).append(int(name))
todo = [int(p) for p, start in roots if (stat(p) or [None] * 20)[19] == start]
victims = []
while todo:
    pid = todo.pop()
    victims.append(pid)
    todo.extend(tree.get(pid, []))
for pid in victims:
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
"""


def _children(pid: int) -> dict[int, str]:
    """Direct children of ``pid`` with their start times (from /proc; empty elsewhere)."""
    out: dict[int, str] = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return out
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            out[int(name)] = fields[19]
    return out


def _start_reaper(roots: dict[int, str]) -> subprocess.Popen | None:
    """A process that kills the trees of ``roots`` once our end of its pipe closes.

    It outlives the driver (a SIGKILL of the driver closes the pipe too), so a local Ray
    instance never outlives the sweep that started it.
    """
    if not roots:
        return None
    args = [f"{pid}:{start}" for pid, start in roots.items()]
    return subprocess.Popen([sys.executable, "-c", _REAPER, *args], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
