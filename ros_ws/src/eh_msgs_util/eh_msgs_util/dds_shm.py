# Copyright 2026 eh-bench maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Shared-memory files Fast DDS left behind when a process was killed, and their removal.

Fast DDS's shared-memory transport keeps, in ``/dev/shm``, a segment per
participant (``fastrtps_<16 hex>``, 4 MiB with the bench profile) and a port per
locator (``fastrtps_port<N>``, with a named semaphore ``sem.fastrtps_port<N>_mutex``).
Beside each is a lock file (``_el`` exclusive, ``_sl`` shared) that its owner
holds with ``flock`` for as long as it lives. A process that ends normally
removes its files; one that is killed (the bench's tests kill nodes on purpose, a
user kills a hung run) leaves them, lock files unlocked. They cost memory, and a
port whose owner died inside one of the port's inter-process locks can leave that
lock taken: the next participant that opens the port (the next run in the same
ROS domain) then waits for it without end.

:func:`remove_zombie_files` removes what eProsima's own ``fastdds shm clean``
removes: every segment and port whose lock file nobody holds. It also leaves
alone files younger than ``min_age_s``: between creating a segment and locking it
a starting participant holds no lock, and a cleaner must not take its files.
"""

from __future__ import annotations

import fcntl
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

SHM_DIRECTORY = Path("/dev/shm")
#: Older than this, an unlocked lock file's owner has certainly ended: participants
#: lock their files within milliseconds of creating them.
MIN_AGE_S = 60.0

_SEGMENT_LOCK = re.compile(r"^fastrtps_[0-9a-z]{16}_(el|sl)$")
_PORT_LOCK = re.compile(r"^fastrtps_port\d{1,5}_(el|sl)$")


@dataclass
class Removed:
    """What one clean removed: file names, by kind."""

    segments: list[str] = field(default_factory=list)
    ports: list[str] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.segments or self.ports)

    def describe(self) -> str:
        return (f"removed {len(self.segments)} Fast DDS shared-memory segment(s) and {len(self.ports)} port(s) "
                f"left by ended processes")


def _is_held(lock_file: Path) -> bool:
    """Whether a live process holds ``flock`` on the file (an exclusive try fails)."""
    try:
        descriptor = os.open(lock_file, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:
        return True  # gone, or not ours to open: not a zombie this process can prove
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    else:
        fcntl.flock(descriptor, fcntl.LOCK_UN)
        return False
    finally:
        os.close(descriptor)


def _old_enough(path: Path, now: float, min_age_s: float) -> bool:
    try:
        return now - path.lstat().st_mtime >= min_age_s
    except OSError:
        return False


def remove_zombie_files(directory: Path = SHM_DIRECTORY, min_age_s: float = MIN_AGE_S) -> Removed:
    """Remove the segments and ports of ended processes from ``directory``; what was removed.

    A segment or port is removed when it has a lock file, every lock file it has
    is older than ``min_age_s``, and no process holds any of them. Files of other
    users that this process may not open or remove are left as they are; nothing
    here raises for them.
    """
    removed = Removed()
    try:
        names = set(os.listdir(directory))
    except OSError:
        return removed
    locks: dict[str, list[Path]] = {}
    for name in names:
        if _SEGMENT_LOCK.match(name) or _PORT_LOCK.match(name):
            locks.setdefault(name[: -len("_el")], []).append(directory / name)
    now = time.time()
    for data_name in sorted(locks):
        lock_files = locks[data_name]
        if not all(_old_enough(lock, now, min_age_s) and not _is_held(lock) for lock in lock_files):
            continue
        is_port = data_name.startswith("fastrtps_port")
        companions = [directory / f"sem.{data_name}_mutex"] if is_port else []
        try:
            for path in [directory / data_name, *companions, *lock_files]:
                path.unlink(missing_ok=True)
        except OSError:
            continue  # another user's files: not ours to remove
        (removed.ports if is_port else removed.segments).append(data_name)
    return removed
