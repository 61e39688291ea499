"""The uncompiled side of the kernels' bit-for-bit tests (eh_msgs_util.jit).

A test module traces a fixed run in its own process, where the kernels are
compiled, and runs itself in a subprocess with ``EH_BENCH_JIT=0``, where they are
the plain Python functions; its ``__main__`` prints the same trace as JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from eh_msgs_util import jit


def uncompiled_trace(test_module_file: str, *args: str) -> dict:
    """The JSON that ``test_module_file`` (given ``args``) prints when run with the kernels left as Python."""
    env = dict(os.environ, **{jit.JIT_ENV: "0"})
    done = subprocess.run([sys.executable, str(Path(test_module_file).resolve()), *args], env=env, capture_output=True,
                          text=True, timeout=600, check=False, cwd=Path(__file__).resolve().parents[1])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def assert_same_rows(compiled: dict, python: dict, ticks: int) -> None:
    """Both traces are what they claim, ``ticks`` rows long, and equal row by row (hex floats)."""
    assert compiled["compiled"] and not python["compiled"]
    assert len(compiled["rows"]) == len(python["rows"]) == ticks
    for k, (a, b) in enumerate(zip(compiled["rows"], python["rows"])):
        assert a == b, f"tick {k}: compiled {a} != Python {b}"
