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

"""Compiled kernels: numba where it is installed, the same Python source where not.

A kernel is a plain Python function over floats and float64 arrays, decorated with
:func:`kernel`. With numba installed it is compiled on first use and cached, so
later processes load it in a fraction of a second; without numba, or with
``EH_BENCH_JIT=0`` in the environment, it stays the Python function it was
written as. Both run the same source with IEEE double arithmetic in the same
order (no fast-math, no fused multiply-add), so they give the same results bit
for bit: the tests run every kernel both ways and compare.

The plant models' physics (``eh_plant_sim.models``) and the adaptive laws' tick
(``eh_controllers.laws``) are kernels; this module is their one switch and cache.

The cache lives in a per-user directory named after a digest of every source of
the packages that hold kernels (``NUMBA_CACHE_DIR``, unless the user set it):
numba checks a cached kernel against its own file only, not the kernels it calls
from other modules (numba issue 1833), so a changed ``friction.py`` would
otherwise leave stale machine code in the models' caches. A read-only install
keeps working too.

Why compiled: a 1 ms tick of the stiff hydraulic plants takes 5 to 50 RK4
sub-steps (more with seal friction), several microseconds each in CPython, which
held the in-process loop to a few times real time on a slow machine; an adaptive
law's tick in CPython held the in-process pneumatic bench below 50x real time.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar, cast

__all__ = ["kernel", "COMPILED", "JIT_ENV", "CACHE_DIR_ENV", "kernel_sources_digest"]

#: Environment variable that turns compilation off when set to ``0``.
JIT_ENV = "EH_BENCH_JIT"
#: numba's own setting of where its cache goes.
CACHE_DIR_ENV = "NUMBA_CACHE_DIR"

F = TypeVar("F", bound=Callable)

#: The packages whose modules hold kernels (found without importing them: this
#: package is imported by the other two, never the reverse).
KERNEL_PACKAGES = ("eh_msgs_util", "eh_plant_sim", "eh_controllers")


def _package_dirs() -> list[Path]:
    dirs = []
    for name in KERNEL_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            dirs += sorted(Path(location).resolve() for location in spec.submodule_search_locations)
    return dirs


def kernel_sources_digest() -> str:
    """A digest of every module of the kernel packages (kernels import kernels across modules)."""
    digest = hashlib.sha256()
    for package in _package_dirs():
        for path in sorted(package.rglob("*.py")):
            digest.update(f"{package.name}/{path.relative_to(package).as_posix()}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _default_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "eh_bench" / "numba" / kernel_sources_digest()


if os.environ.get(JIT_ENV, "1") != "0" and CACHE_DIR_ENV not in os.environ:
    os.environ[CACHE_DIR_ENV] = str(_default_cache_dir())

try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is pinned in the development environment
    _NUMBA_INSTALLED = False
else:
    _NUMBA_INSTALLED = True

#: Whether kernels are compiled in this process.
COMPILED: bool = _NUMBA_INSTALLED and os.environ.get(JIT_ENV, "1") != "0"


def kernel(function: F) -> F:
    """Compile ``function`` with numba (nopython, cached, GIL released) when enabled.

    ``error_model="python"`` (numba's default) keeps Python's semantics: a division
    by zero raises ZeroDivisionError in both forms instead of giving inf in one.
    """
    if not COMPILED:
        return function
    compiled = _numba.njit(cache=True, nogil=True, fastmath=False, error_model="python")(function)
    # The Dispatcher takes the calls of the function it compiled, with the same arguments and results.
    return cast(F, compiled)
