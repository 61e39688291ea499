"""Read a bench recording (rosbag2 MCAP bag, or a bare ``.mcap``) into numpy arrays.

A bag is either

* a rosbag2 bag directory: ``metadata.yaml`` plus the ``.mcap`` files it lists in
  ``relative_file_paths`` (storage ``mcap``; ``sqlite3`` bags are refused with a
  clear error), or
* a directory without ``metadata.yaml``: every ``*.mcap`` file in it, in natural
  name order (a bag whose writer was killed before it wrote the metadata), or
* a single ``.mcap`` file.

Each MCAP file is read front to back by the bench's one MCAP scanner
(:mod:`eh_bench.bag.mcap_scan`, on ``mcap``'s public API), a chunk at a time;
the payloads of each bench topic are gathered with numpy into one buffer per
topic. No Python object is kept per message: receive times and payload lengths
are numpy arrays, and decoding happens afterwards on the whole topic at once
(see :func:`decode_joint_states`). A file without a footer, or one that ends in
the middle of a record, is read up to the last complete record (a partly
written chunk is lost) and the recording is flagged ``truncated``. A chunk that
fails its CRC check or does not decompress is left out and counted in
``damaged_chunks``.

A bag is untrusted input: ``metadata.yaml`` is refused if it is larger than
``METADATA_MAX_BYTES``, uses YAML anchors or aliases (rosbag2 writes none; nested
aliases make a "YAML bomb") or has a ``custom_data`` that is not a map of
strings; JSON in ``custom_data`` and on the info topics is decoded only up to a
bounded size and nesting.

Topics are matched by suffix, so a namespaced bench (``/rig_a/bench/state``)
reads like the default one; if a bag holds several benches, pass ``namespace``.
``/clock`` is matched exactly (or by suffix ``/clock``) and only counted.

Per-tick JointState messages are decoded by hand (CDR, both byte orders). The
first message of a topic fixes its layout (names); messages with other names, a
tick that is not a non-negative integer, non-empty ``velocity``/``effort`` or
malformed CDR are rejected and counted per reason in ``SignalTable.rejected``,
as ``eh_msgs_util.contract`` does on the live topics. Padding and trailing bytes
are ignored (rclpy's serializer leaves uninitialised padding and 8 spare bytes
at the end, which rosbags' strict deserializer refuses).
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Iterable
from typing import Any

import numpy as np
import yaml

from eh_msgs_util import bounded_json

from .mcap_scan import McapScanner, MessageBatch, gather
from .untrusted_yaml import NoAliasLoader, yaml_error_line

__all__ = [
    "BagError",
    "BenchRecording",
    "SignalTable",
    "bag_files",
    "decode_joint_state",
    "decode_joint_states",
    "decode_string",
    "read_bench_bag",
]

TICK_NAME = "tick"

#: Topic suffixes (a namespace may precede them) of the per-tick JointState topics.
SIGNAL_SUFFIXES = {
    "state": "/bench/state",
    "command": "/bench/command",
    "reference": "/bench/reference",
    "estimates": "/bench/estimates",
    "timing": "/bench/timing",
    "truth": "/bench/truth",
}
#: Topic suffixes of the latched JSON description topics.
INFO_SUFFIXES = {
    "plant_info": "/bench/plant_info",
    "controller_info": "/bench/controller_info",
    "run_info": "/bench/run_info",
    "run_status": "/bench/run_status",
}
CLOCK_TOPIC = "/clock"

JOINT_STATE_TYPES = ("sensor_msgs/msg/JointState", "sensor_msgs/JointState")
STRING_TYPES = ("std_msgs/msg/String", "std_msgs/String")

#: Distinct layouts per payload length decoded vectorised before falling back to one by one.
MAX_LAYOUTS_PER_LENGTH = 8



class BagError(ValueError):
    """The path is not a readable bench bag (not a bag, no bench state topic...)."""


class CdrError(ValueError):
    """A CDR payload is malformed."""


# --------------------------------------------------------------------------- data


@dataclass
class SignalTable:
    """One per-tick topic as arrays, in the order the messages were recorded.

    ``names`` are the signals after ``tick``; ``values[:, i]`` is signal
    ``names[i]``. ``log_times_ns`` is the time the recorder wrote each message
    (MCAP log time). ``rejected`` counts messages left out, by reason.
    """

    topic: str
    names: tuple[str, ...]
    ticks: np.ndarray
    stamps_ns: np.ndarray
    values: np.ndarray
    log_times_ns: np.ndarray | None = None
    rejected: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.ticks.shape[0])

    def column(self, name: str) -> np.ndarray:
        try:
            index = self.names.index(name)
        except ValueError:
            raise KeyError(
                f"{self.topic} has no signal {name!r}; it has {', '.join(self.names) or 'none'}"
            ) from None
        return self.values[:, index]

    def __contains__(self, name: object) -> bool:
        return name in self.names

    @property
    def rejected_count(self) -> int:
        return sum(self.rejected.values())


@dataclass
class BenchRecording:
    """Everything a bench bag holds, decoded.

    ``plant_info``, ``controller_info`` and ``run_info`` are the last valid JSON
    object seen on their topic ({} if none); ``run_status`` likewise (the last
    status published). ``message_counts`` counts every message per full topic
    name, including ones that are not decoded (``/clock``, unknown topics).
    """

    path: Path
    state: SignalTable | None
    command: SignalTable | None
    reference: SignalTable | None
    estimates: SignalTable | None
    plant_info: dict
    controller_info: dict
    run_info: dict
    run_status: dict
    message_counts: dict[str, int]
    truncated: bool
    namespace: str = ""
    files: tuple[Path, ...] = ()
    topic_types: dict[str, str] = field(default_factory=dict)
    bag_metadata: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    timing: SignalTable | None = None
    #: The plant's true state (``bench/truth``); None in bags recorded before it existed.
    truth: SignalTable | None = None
    #: Chunks left out because they are damaged (CRC mismatch, not decompressable); their
    #: messages are missing from the tables.
    damaged_chunks: int = 0
    #: The data section's CRC was set and does not match: something outside the chunks is damaged.
    damaged_data: bool = False

    def table(self, kind: str) -> SignalTable | None:
        if kind not in SIGNAL_SUFFIXES:
            raise KeyError(f"unknown signal kind {kind!r}; one of {', '.join(SIGNAL_SUFFIXES)}")
        return getattr(self, kind)

    @property
    def clock_messages(self) -> int:
        """Messages on ``/clock`` (or a remapped ``.../clock``)."""
        return sum(n for t, n in self.message_counts.items() if t.endswith(CLOCK_TOPIC))


# --------------------------------------------------------------------------- CDR


@dataclass(frozen=True)
class JointStateLayout:
    """A decoded JointState plus where its parts sit in the payload."""

    stamp_ns: int
    frame_id: str
    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]
    little_endian: bool
    position_offset: int  # byte offset of position[0] in the payload (with the 4-byte header)
    significant: tuple[tuple[int, int], ...]  # byte ranges that define the layout


def _cdr_header(data: bytes | memoryview) -> str:
    if len(data) < 4:
        raise CdrError(f"payload of {len(data)} bytes is shorter than the CDR header")
    if data[0] != 0 or data[1] not in (0, 1):
        raise CdrError(f"unsupported CDR encapsulation {bytes(data[:2]).hex()} (want plain CDR)")
    return "<" if data[1] == 1 else ">"


def decode_joint_state(data: bytes | memoryview | np.ndarray) -> JointStateLayout:
    """Decode one ``sensor_msgs/msg/JointState`` CDR payload (either byte order).

    Padding bytes are not checked and bytes after the message are ignored.
    Raises :class:`CdrError` if the payload is malformed.
    """
    data = bytes(data)
    e = _cdr_header(data)
    size = len(data)
    u32 = struct.Struct(e + "I").unpack_from
    pos = 4
    sig: list[tuple[int, int]] = [(0, 2)]

    def need(n: int, what: str) -> None:
        if pos + n > size:
            raise CdrError(f"payload ends inside {what} (needs {pos + n} bytes, has {size})")

    def align(n: int) -> None:
        nonlocal pos
        pos += (-(pos - 4)) % n

    def read_u32(what: str, significant: bool = True) -> int:
        nonlocal pos
        align(4)
        need(4, what)
        (value,) = u32(data, pos)
        if significant:
            sig.append((pos, pos + 4))
        pos += 4
        return value

    def read_string(what: str) -> str:
        nonlocal pos
        length = read_u32(f"the length of {what}")
        need(length, what)
        raw = data[pos : pos + length]
        sig.append((pos, pos + length))
        pos += length
        if raw.endswith(b"\0"):
            raw = raw[:-1]
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise CdrError(f"{what} is not UTF-8") from None

    def read_doubles(what: str) -> tuple[tuple[float, ...], int]:
        nonlocal pos
        count = read_u32(f"the length of {what}")
        if count == 0:
            return (), pos
        align(8)
        need(8 * count, what)
        start = pos
        values = struct.unpack_from(f"{e}{count}d", data, pos)
        pos += 8 * count
        return values, start

    need(8, "header.stamp")
    sec, nanosec = struct.unpack_from(e + "iI", data, 4)
    pos = 12
    frame_id = read_string("header.frame_id")
    count = read_u32("the length of name")
    if count > size:
        raise CdrError(f"name claims {count} entries in a {size}-byte payload")
    names = tuple(read_string(f"name[{i}]") for i in range(count))
    position, position_offset = read_doubles("position")
    velocity, _ = read_doubles("velocity")
    if velocity:
        sig.append((pos - 8 * len(velocity), pos))
    effort, _ = read_doubles("effort")
    if effort:
        sig.append((pos - 8 * len(effort), pos))
    return JointStateLayout(
        stamp_ns=sec * 1_000_000_000 + nanosec,
        frame_id=frame_id,
        names=names,
        position=tuple(position),
        velocity=tuple(velocity),
        effort=tuple(effort),
        little_endian=e == "<",
        position_offset=position_offset,
        significant=tuple(sig),
    )


def decode_string(data: bytes | memoryview) -> str:
    """Decode one ``std_msgs/msg/String`` CDR payload."""
    data = bytes(data)
    e = _cdr_header(data)
    if len(data) < 8:
        raise CdrError("payload ends inside the string length")
    (length,) = struct.unpack_from(e + "I", data, 4)
    if 8 + length > len(data):
        raise CdrError(f"string of {length} bytes in a {len(data)}-byte payload")
    raw = data[8 : 8 + length]
    if raw.endswith(b"\0"):
        raw = raw[:-1]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CdrError("string is not UTF-8") from None


@dataclass
class DecodedSignals:
    names: tuple[str, ...] | None
    order: np.ndarray  # receive index of each accepted message
    ticks: np.ndarray
    stamps_ns: np.ndarray
    values: np.ndarray
    rejected: dict[str, int]


def _reject(rejected: dict[str, int], reason: str, count: int = 1) -> None:
    if count:
        rejected[reason] = rejected.get(reason, 0) + count


def decode_joint_states(
    buffer: bytes | bytearray | memoryview,
    lengths: Iterable[int] | np.ndarray,
    names: tuple[str, ...] | None = None,
) -> DecodedSignals:
    """Decode many concatenated JointState payloads (``lengths`` bytes each) at once.

    ``names`` is the expected layout (including ``tick`` first); if ``None`` the
    first decodable message fixes it. Messages of one length are viewed as rows
    of a 2-D byte array; rows whose layout bytes (every length field and name,
    not the stamp, the values or padding) equal those of a template row are
    decoded together with numpy views. Returns the accepted messages in receive
    order (``order`` = their index in the input) and the rejections by reason.
    """
    raw = np.frombuffer(buffer, dtype=np.uint8)
    lens = np.asarray(lengths if isinstance(lengths, np.ndarray) else np.array(lengths, np.int64))
    lens = lens.astype(np.int64, copy=False)
    n = lens.shape[0]
    rejected: dict[str, int] = {}
    if n == 0:
        empty = np.zeros(0, np.int64)
        width = max(len(names) - 1, 0) if names else 0
        return DecodedSignals(names, empty, empty, empty.copy(), np.zeros((0, width)), rejected)
    offsets = np.zeros(n, np.int64)
    np.cumsum(lens[:-1], out=offsets[1:])
    if int(offsets[-1] + lens[-1]) != raw.shape[0]:
        raise ValueError(f"lengths add up to {int(offsets[-1] + lens[-1])}, buffer has {raw.shape[0]}")

    # The layout is fixed by the first message in receive order that decodes.
    if names is None:
        for i in range(n):
            try:
                candidate = decode_joint_state(raw[offsets[i] : offsets[i] + lens[i]])
            except CdrError:
                continue
            names = candidate.names
            break
    if names is None:
        _reject(rejected, "malformed CDR", n)
        empty = np.zeros(0, np.int64)
        return DecodedSignals(None, empty, empty, empty.copy(), np.zeros((0, 0)), rejected)
    width = len(names)

    parts_order, parts_pos, parts_stamp = [], [], []
    unique_lengths, inverse = np.unique(lens, return_inverse=True)
    for g, length in enumerate(unique_lengths.tolist()):
        if len(unique_lengths) == 1:
            idx = np.arange(n)
            rows = raw.reshape(n, length)
        else:
            idx = np.flatnonzero(inverse == g)
            rows = _gather_rows(raw, offsets[idx], length)
        # Vectorised per layout: the first remaining row is the template, the rows
        # equal to it in every layout byte decode with numpy views; repeat on the
        # rest for a few layouts, then decode what is left one by one.
        remaining = np.arange(len(idx))
        for _ in range(MAX_LAYOUTS_PER_LENGTH):
            if remaining.size == 0:
                break
            first = int(remaining[0])
            try:
                template = decode_joint_state(rows[first])
            except CdrError:
                _reject(rejected, "malformed CDR")
                remaining = remaining[1:]
                continue
            sig = np.concatenate([np.arange(a, b) for a, b in template.significant])
            cand = rows if remaining.size == rows.shape[0] else rows[remaining]
            conform = (cand[:, sig] == rows[first, sig]).all(axis=1)
            problem = _layout_problem(template, names)
            if problem:
                _reject(rejected, problem, int(conform.sum()))
            else:
                sel = cand if conform.all() else cand[conform]
                e = "<" if template.little_endian else ">"
                po = template.position_offset
                if width:
                    pos = np.ascontiguousarray(sel[:, po : po + 8 * width]).view(e + "f8")
                    pos = pos.reshape(-1, width).astype(np.float64, copy=False)
                else:
                    pos = np.zeros((sel.shape[0], 0))
                sec = np.ascontiguousarray(sel[:, 4:8]).view(e + "i4").reshape(-1)
                nsec = np.ascontiguousarray(sel[:, 8:12]).view(e + "u4").reshape(-1)
                parts_order.append(idx[remaining[conform]])
                parts_pos.append(pos)
                parts_stamp.append(sec.astype(np.int64) * 1_000_000_000 + nsec.astype(np.int64))
            remaining = remaining[~conform]
        if remaining.size:
            o_order, o_pos, o_stamp = [], [], []
            for r in remaining.tolist():
                try:
                    msg = decode_joint_state(rows[r])
                except CdrError:
                    _reject(rejected, "malformed CDR")
                    continue
                problem = _layout_problem(msg, names)
                if problem:
                    _reject(rejected, problem)
                    continue
                o_order.append(int(idx[r]))
                o_pos.append(msg.position)
                o_stamp.append(msg.stamp_ns)
            if o_order:
                parts_order.append(np.array(o_order, np.int64))
                parts_pos.append(np.array(o_pos, np.float64).reshape(-1, width))
                parts_stamp.append(np.array(o_stamp, np.int64))

    if parts_order:
        order = np.concatenate(parts_order)
        position = np.concatenate(parts_pos) if len(parts_pos) > 1 else parts_pos[0]
        stamps = np.concatenate(parts_stamp)
        if len(parts_order) > 1:
            sort = np.argsort(order, kind="stable")
            order, position, stamps = order[sort], position[sort], stamps[sort]
    else:
        order = np.zeros(0, np.int64)
        position = np.zeros((0, width))
        stamps = np.zeros(0, np.int64)

    # The tick must be a non-negative integer (exact in a double up to 2**53).
    if width:
        tick_f = position[:, 0]
        good = np.isfinite(tick_f) & (tick_f >= 0) & (tick_f < 2.0**53) & (tick_f == np.floor(tick_f))
    else:
        good = np.zeros(order.shape[0], bool)
    bad = int((~good).sum())
    if bad:
        _reject(rejected, "tick is not a non-negative integer", bad)
        order, position, stamps = order[good], position[good], stamps[good]
    ticks = position[:, 0].astype(np.int64) if width else np.zeros(0, np.int64)
    values = np.ascontiguousarray(position[:, 1:])
    return DecodedSignals(tuple(names), order, ticks, stamps, values, rejected)


def _layout_problem(msg: JointStateLayout, names: tuple[str, ...]) -> str | None:
    if msg.names != tuple(names):
        return f"names {list(msg.names)} do not match {list(names)}"
    if len(msg.position) != len(names):
        return f"{len(msg.position)} values in 'position' for {len(names)} names"
    if msg.velocity or msg.effort:
        return "'velocity' and 'effort' must be empty"
    if not names or names[0] != TICK_NAME:
        return f"first name must be {TICK_NAME!r}"
    return None


def _gather_rows(raw: np.ndarray, starts: np.ndarray, length: int, block: int = 8192) -> np.ndarray:
    """Rows ``raw[s : s + length]`` for each start, copied block-wise to bound memory."""
    out = np.empty((starts.shape[0], length), np.uint8)
    cols = np.arange(length)
    for b in range(0, starts.shape[0], block):
        out[b : b + block] = raw[starts[b : b + block, None] + cols]
    return out


# --------------------------------------------------------------------------- files


def _natural_key(path: Path) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


#: rosbag2 writes a few kB of metadata.yaml (a few hundred bytes per topic); a bag's own file is
#: untrusted input, so anything this much larger is refused rather than parsed.
METADATA_MAX_BYTES = 4 << 20
#: What one custom_data entry may hold, and how deeply its JSON may nest.
CUSTOM_DATA_MAX_CHARS = 1 << 20
JSON_MAX_DEPTH = bounded_json.MAX_DEPTH


class _MetadataLoader(NoAliasLoader):
    refusal = "YAML anchors and aliases (&name, *name), which rosbag2 metadata never has"


def _load_metadata(meta_path: Path) -> dict:
    """A bag's ``metadata.yaml``, read as untrusted input: bounded, no aliases, type-checked."""
    try:
        size = meta_path.stat().st_size
        if size > METADATA_MAX_BYTES:
            raise BagError(f"{meta_path}: {size} bytes, more than the {METADATA_MAX_BYTES >> 20} MiB any "
                           "rosbag2 metadata needs; refused")
        text = meta_path.read_bytes().decode("utf-8")
        meta = yaml.load(text, Loader=_MetadataLoader)  # noqa: S506 - a safe loader, without aliases
    except (yaml.YAMLError, UnicodeDecodeError, RecursionError) as exc:
        problem = yaml_error_line(exc, ", line {line}, column {column}")
        raise BagError(f"{meta_path}: not valid rosbag2 metadata ({problem})") from None
    except OSError as exc:
        raise BagError(f"{meta_path}: cannot be read ({exc.strerror or exc})") from None
    info = meta.get("rosbag2_bagfile_information") if isinstance(meta, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta_path}: not rosbag2 metadata (no rosbag2_bagfile_information)")
    custom = info.get("custom_data")
    if custom is not None and not (
        isinstance(custom, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in custom.items())
    ):
        raise BagError(f"{meta_path}: custom_data must map names to strings, as rosbag2 writes it")
    paths = info.get("relative_file_paths")
    if paths is not None and not (isinstance(paths, list) and all(isinstance(p, str) for p in paths)):
        raise BagError(f"{meta_path}: relative_file_paths must be a list of file names")
    return meta


def bag_files(path: str | Path) -> tuple[list[Path], dict]:
    """The MCAP files of a bag and its rosbag2 metadata ({} if it has none).

    Raises :class:`BagError` if ``path`` is not a bag.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such file or directory")
    if path.is_file():
        if path.name == "metadata.yaml":
            return bag_files(path.parent)
        if path.suffix != ".mcap":
            raise BagError(f"{path}: not a bag (expected a .mcap file or a rosbag2 bag directory)")
        return [path], {}
    meta_path = path / "metadata.yaml"
    if meta_path.exists():
        meta = _load_metadata(meta_path)
        info = meta["rosbag2_bagfile_information"]
        storage = info.get("storage_identifier", "mcap")
        if storage != "mcap":
            raise BagError(
                f"{path}: storage {storage!r} is not supported, only MCAP bags "
                "(convert with `rosbags-convert` or record with MCAP storage)"
            )
        listed = [path / p for p in info.get("relative_file_paths") or []]
        files = [p for p in listed if p.is_file()]
        if not files:
            files = sorted(path.glob("*.mcap"), key=_natural_key)
        if not files:
            raise BagError(f"{path}: metadata.yaml lists {[p.name for p in listed]} but none exists")
        return files, info
    files = sorted((p for p in path.glob("*.mcap") if p.is_file()), key=_natural_key)
    if not files:
        hint = ""
        if (path / "bag").is_dir():
            hint = f"; did you mean {path / 'bag'}?"
        raise BagError(f"{path}: not a bag (no metadata.yaml and no .mcap file){hint}")
    return files, {}


class _Topic:
    """Payloads of one topic in one buffer; their lengths and log times as numpy blocks (one per chunk)."""

    __slots__ = ("name", "msgtype", "encoding", "buf", "_lens", "_logt", "count")

    def __init__(self, name: str, msgtype: str, encoding: str) -> None:
        self.name, self.msgtype, self.encoding = name, msgtype, encoding
        # One growing buffer, not a block per chunk joined at the end: that would hold the
        # payloads twice at its peak (measured: 124 MB against 91 MB for the 60 s benchmark bag).
        self.buf = bytearray()
        self._lens: list[np.ndarray] = []
        self._logt: list[np.ndarray] = []
        self.count = 0

    def add(self, batch: MessageBatch) -> None:
        # .data: the array's memoryview (numpy's stubs declare ndarray a buffer only from Python 3.12 on).
        self.buf += gather(batch.data, batch.starts, batch.lengths).data
        self._lens.append(batch.lengths)
        self._logt.append(batch.log_times)
        self.count += len(batch)

    @staticmethod
    def _joined(blocks: list[np.ndarray], dtype) -> np.ndarray:
        if len(blocks) != 1:
            blocks[:] = [np.concatenate(blocks) if blocks else np.zeros(0, dtype)]
        return blocks[0]

    @property
    def lens(self) -> np.ndarray:
        return self._joined(self._lens, np.int64)

    @property
    def logt(self) -> np.ndarray:
        return self._joined(self._logt, np.int64)

    def release(self) -> None:
        self.buf, self._lens, self._logt = bytearray(), [], []


_DECODED_SUFFIXES = (*SIGNAL_SUFFIXES.values(), *INFO_SUFFIXES.values())


def _wanted(topic: str) -> bool:
    """Whether a topic's payloads are kept for decoding (others are only counted)."""
    return topic.endswith(_DECODED_SUFFIXES)


class _McapScan:
    """The bench topics of one or more MCAP files, through :class:`~.mcap_scan.McapScanner`."""

    def __init__(self) -> None:
        self.topics: dict[str, _Topic] = {}
        self.counts: dict[str, int] = {}
        self.types: dict[str, str] = {}
        self.truncated = False
        self.damaged_chunks = 0
        self.damaged_data = False
        self.warnings: list[str] = []

    def read_file(self, path: Path) -> None:
        self._schemas: dict[int, str] = {}
        self._sinks: dict[int, _Topic] = {}  # channel id -> the topic whose payloads are kept
        self._channel_topic: dict[int, str] = {}
        self._other: dict[int, int] = {}
        scanner = McapScanner(path, self)
        try:
            scanner.poll()
        except ValueError as exc:  # bad magic
            raise BagError(str(exc)) from None
        except OSError as exc:
            raise BagError(f"{path}: cannot be read ({exc.strerror or exc})") from None
        scanner.finish()
        if scanner.profile is not None and scanner.profile not in ("ros2", ""):
            self.warnings.append(f"{path.name}: MCAP profile {scanner.profile!r}, not 'ros2'")
        self.warnings.extend(scanner.warnings)
        self.truncated |= scanner.truncated
        self.damaged_chunks += scanner.damaged_chunks
        self.damaged_data |= scanner.damaged_data
        for cid, count in self._other.items():
            topic = self._channel_topic.get(cid, f"<channel {cid}>")
            self.counts[topic] = self.counts.get(topic, 0) + count

    # ScanSink
    def schema(self, schema_id: int, name: str) -> None:
        self._schemas[schema_id] = name

    def channel(self, cid: int, topic: str, schema_id: int, encoding: str) -> None:
        msgtype = self._schemas.get(schema_id, "")
        self._channel_topic[cid] = topic
        self.types.setdefault(topic, msgtype)
        if not _wanted(topic):
            self._sinks.pop(cid, None)
            return
        acc = self.topics.get(topic)
        if acc is None:
            acc = self.topics[topic] = _Topic(topic, msgtype, encoding)
        self._sinks[cid] = acc

    def messages(self, batch: MessageBatch) -> None:
        cids = batch.channel_ids
        first = int(cids[0])
        present = [first] if (cids == first).all() else np.unique(cids).tolist()
        for cid in present:
            part = batch if len(present) == 1 else batch.select(cids == cid)
            acc = self._sinks.get(cid)
            if acc is None:
                self._other[cid] = self._other.get(cid, 0) + len(part)
            else:
                acc.add(part)

# --------------------------------------------------------------------------- reader


def _choose_namespace(topics: Iterable[str], namespace: str | None, path: Path) -> str:
    suffix = SIGNAL_SUFFIXES["state"]
    found = sorted(t for t in topics if t.endswith(suffix))
    if namespace is not None:
        ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
        if ns + suffix not in found:
            raise BagError(
                f"{path}: no bench state topic {ns + suffix!r} in the bag"
                + (f" (it has {', '.join(found)})" if found else "")
            )
        return ns
    if not found:
        return ""
    if len(found) > 1:
        raise BagError(
            f"{path}: several benches in one bag ({', '.join(found)}); pass namespace= to choose one"
        )
    return found[0][: -len(suffix)]


def _info(acc: _Topic | None, kind: str, warnings: list[str]) -> dict:
    """The last message on a JSON info topic that decodes to an object."""
    if acc is None or not acc.count:
        return {}
    if acc.msgtype and acc.msgtype not in STRING_TYPES:
        warnings.append(f"{acc.name}: type {acc.msgtype}, expected std_msgs/msg/String; ignored")
        return {}
    lens = acc.lens
    ends = np.cumsum(lens)
    for i in range(len(lens) - 1, -1, -1):
        start = int(ends[i] - lens[i])
        try:
            value = bounded_json.loads(decode_string(memoryview(acc.buf)[start : int(ends[i])]), JSON_MAX_DEPTH)
        except (CdrError, ValueError) as exc:
            warnings.append(f"{acc.name}: message {i} is not a JSON object ({exc}); skipped")
            continue
        if isinstance(value, dict):
            return value
        warnings.append(f"{acc.name}: message {i} is JSON {type(value).__name__}, not an object; skipped")
    return {}


def _table(acc: _Topic | None, warnings: list[str]) -> SignalTable | None:
    if acc is None or not acc.count:
        return None
    if acc.msgtype and acc.msgtype not in JOINT_STATE_TYPES:
        warnings.append(f"{acc.name}: type {acc.msgtype}, expected sensor_msgs/msg/JointState; ignored")
        return None
    if acc.encoding and acc.encoding != "cdr":
        warnings.append(f"{acc.name}: message encoding {acc.encoding!r}, expected 'cdr'; ignored")
        return None
    decoded = decode_joint_states(acc.buf, acc.lens)
    logt = acc.logt[decoded.order]
    acc.release()  # payloads no longer needed
    names = decoded.names or (TICK_NAME,)
    if decoded.rejected:
        for reason, count in decoded.rejected.items():
            warnings.append(f"{acc.name}: {count} message(s) rejected: {reason}")
    return SignalTable(
        topic=acc.name,
        names=tuple(names[1:]),
        ticks=decoded.ticks,
        stamps_ns=decoded.stamps_ns,
        values=decoded.values,
        log_times_ns=logt,
        rejected=decoded.rejected,
    )


def read_bench_bag(path: str | Path, namespace: str | None = None) -> BenchRecording:
    """Read a bench bag (directory or bare ``.mcap``) into a :class:`BenchRecording`.

    Raises :class:`BagError` if ``path`` is not a bag, or the bag has no bench
    state topic (``<namespace>/bench/state``) with at least one valid message.
    A bag that ends early (no footer, cut mid-record) is read as far as it goes
    and flagged ``truncated``.
    """
    path = Path(path)
    files, meta = bag_files(path)
    scan = _McapScan()
    for file in files:
        scan.read_file(file)
    all_counts = dict(scan.counts)
    for name, acc in scan.topics.items():
        all_counts[name] = all_counts.get(name, 0) + acc.count
    ns = _choose_namespace(all_counts, namespace, path)
    state_topic = ns + SIGNAL_SUFFIXES["state"]
    warnings = scan.warnings
    _check_metadata_counts(meta, all_counts, warnings)

    tables = {kind: _table(scan.topics.get(ns + s), warnings) for kind, s in SIGNAL_SUFFIXES.items()}
    if tables["state"] is None or len(tables["state"]) == 0:
        present = ", ".join(sorted(all_counts)) or "no topics"
        if state_topic in all_counts:
            why = f"no valid message on the bench state topic {state_topic!r}"
        else:
            why = f"no bench state topic (…{SIGNAL_SUFFIXES['state']})"
        raise BagError(f"{path}: {why}; the bag has {present}" + ("; it is truncated" if scan.truncated else ""))
    infos = {kind: _info(scan.topics.get(ns + s), kind, warnings) for kind, s in INFO_SUFFIXES.items()}
    _check_declared(infos["plant_info"], tables, warnings)
    return BenchRecording(
        path=path,
        state=tables["state"],
        command=tables["command"],
        reference=tables["reference"],
        estimates=tables["estimates"],
        timing=tables["timing"],
        truth=tables["truth"],
        plant_info=infos["plant_info"],
        controller_info=infos["controller_info"],
        run_info=infos["run_info"],
        run_status=infos["run_status"],
        message_counts=dict(sorted(all_counts.items())),
        truncated=scan.truncated,
        namespace=ns,
        files=tuple(files),
        topic_types=dict(sorted(scan.types.items())),
        bag_metadata=meta,
        warnings=warnings,
        damaged_chunks=scan.damaged_chunks,
        damaged_data=scan.damaged_data,
    )


def _check_declared(plant_info: dict, tables: dict, warnings: list[str]) -> None:
    """Warn if the signals recorded differ from what the plant declared."""
    declared = plant_info.get("signal_names")
    state = tables["state"]
    if isinstance(declared, list) and tuple(declared) != state.names:
        warnings.append(f"{state.topic}: signals {list(state.names)} differ from plant_info {declared}")
    command_name, command = plant_info.get("command_name"), tables["command"]
    if isinstance(command_name, str) and command is not None and command.names != (command_name,):
        warnings.append(f"{command.topic}: signals {list(command.names)} differ from plant_info {command_name!r}")


def _check_metadata_counts(meta: dict, counts: dict[str, int], warnings: list[str]) -> None:
    for entry in meta.get("topics_with_message_count") or []:
        try:
            topic = entry["topic_metadata"]["name"]
            listed = int(entry["message_count"])
        except (KeyError, TypeError, ValueError):
            continue
        got = counts.get(topic, 0)
        if got < listed:
            warnings.append(f"{topic}: metadata.yaml lists {listed} messages, the files hold {got}")


def custom_data(meta: dict, key: str) -> Any:
    """A JSON value the writer stored in the bag's ``custom_data`` (None if absent or unusable).

    A bag is untrusted input: an entry longer than ``CUSTOM_DATA_MAX_CHARS`` or nested
    deeper than ``JSON_MAX_DEPTH`` is not decoded (None).
    """
    custom = meta.get("custom_data")
    value = custom.get(key) if isinstance(custom, dict) else None
    if not isinstance(value, str) or len(value) > CUSTOM_DATA_MAX_CHARS or \
            bounded_json.nesting_depth(value) > JSON_MAX_DEPTH:
        return None
    try:
        return json.loads(value)  # its nesting measured just above
    except ValueError:
        return value  # not JSON: the text as it is
