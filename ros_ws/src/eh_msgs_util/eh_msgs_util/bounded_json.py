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

"""JSON text from outside the process, measured before it is decoded.

``json.loads`` recurses once per bracket, so a text of a few thousand nested brackets
raises RecursionError instead of a decoding error, in whatever callback read it. Every
reader of JSON the bench did not write itself (descriptions on latched topics, injected
faults, a bag's custom data) bounds the nesting first: :func:`loads` refuses a text nested
deeper than :data:`MAX_DEPTH` with a ValueError, as it refuses any other text that is not
JSON, each with a message a caller can put after its own subject (``"events: ..."``). No
ROS import: the bag reader uses it without ROS.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["MAX_DEPTH", "loads", "nesting_depth"]

#: Deeper than anything the bench writes (its descriptions nest three or four levels).
MAX_DEPTH = 64


def loads(text: str, max_depth: int = MAX_DEPTH) -> Any:
    """The JSON value ``text`` holds; ValueError, saying why, if it is not JSON or nests deeper than ``max_depth``."""
    if nesting_depth(text) > max_depth:
        raise ValueError(f"JSON nested deeper than {max_depth} levels")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON ({exc.msg} at offset {exc.pos})") from None


def nesting_depth(text: str, quotes: str = '"') -> int:
    """Deepest bracket nesting of ``text`` outside strings quoted by one of ``quotes`` (a bound, not a parse).

    JSON quotes with ``"`` only; YAML's flow style (fault injections) with ``'`` too.
    """
    depth = deepest = 0
    quote = ""
    escaped = False
    for char in text:
        if quote:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == quote:
                quote = ""
        elif char in quotes:
            quote = char
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest
