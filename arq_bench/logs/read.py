"""Read a robot's log, whatever its format, into one :class:`Log`: topics of numpy arrays on a time axis in seconds.

Formats, each read with the library made for it:

* PX4 ULog (``.ulg``) with ``pyulog``: one :class:`Topic` per logged message and instance
  (``multi_id``), its fields as pyulog names them (``accelerometer_m_s2[0]``, ``esc[0].esc_rpm``);
  time from each message's ``timestamp`` (microseconds since boot).
* ROS 1 bags (``.bag``) and ROS 2 bags (a folder with ``metadata.yaml``, its ``.db3`` or ``.mcap``
  file, or a bare ``.mcap``) with ``rosbags`` (no ROS installation): one topic per connection, its
  type as ``sensor_msgs/msg/Imu``; the fields flattened with dots and indices
  (``linear_acceleration.x``, ``orientation_covariance[0]``; a sequence whose length changes
  between messages, or one longer than :data:`MAX_ARRAY`, is left out; the topics of
  :data:`BULK_TYPES` are listed with their rates but not unpacked, and those of a type the bag
  does not define nor rosbags' typestore knows are left out, with a note). Time: each message's
  ``header.stamp`` where every message has a non-zero one (the sensor's time), else the time the
  bag recorded it. The message definitions come from the bag (MCAP, ROS 1) or from rosbags'
  typestore of the standard messages (ROS 2 sqlite3 bags, which carry none).
* CSV with a header row of column names: one topic named ``csv``; its time column is the first
  of :data:`CSV_TIME_COLUMNS` present (or the one named), in seconds (``_ms``, ``_us``, ``_ns``
  endings are scaled).

Every topic's time axis is in seconds since :attr:`Log.origin_s`, so the topics share one
clock: a ULog's start (pyulog's ``start_timestamp``; a message stamped before it has a negative
time, one stamped 0, never set, is left out), a bag's or CSV's first time stamp. Values are as
the log holds them (units and frames of the source: :mod:`arq_bench.logs.mapping` converts them
to the bench's).

Bad logs raise :class:`~arq_bench.errors.ArqError` with one line naming the file (and topic):
an empty file, an unknown format, a file the library cannot parse, a log with no messages, a
topic whose time goes backwards. Truncation: a ULog has no footer, so a file that stops at a
message boundary is complete as far as anyone can tell; pyulog drops a last message cut in half
and reads the rest. What counts: a ULog whose header or message definitions are cut (no data
message can be read) is refused; one cut inside its data is read up to its last whole message,
and :attr:`Log.notes` says ``truncated`` when the file ends inside a message (the chain of
message sizes runs past the end of the file) or pyulog reports damage (``file_corruption``). A ROS bag that
rosbags cannot open (a cut sqlite3 database, an MCAP without its summary that cannot be
scanned) is refused.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ArqError

CSV_TIME_COLUMNS = ("time", "t", "timestamp", "time_s", "t_s", "time_ms", "time_us", "time_ns", "timestamp_us")
"""Names taken as a CSV's time column, in this order (case-insensitive), when none is named."""

GAP_PERIODS = 5.0
"""A gap is an interval longer than this many of the topic's median periods (a lost burst of
messages, not the jitter of a scheduler: PX4's logger and a ROS publisher jitter by well under
one period)."""

BULK_TYPES = frozenset({"sensor_msgs/Image", "sensor_msgs/CompressedImage", "sensor_msgs/PointCloud2",
                        "sensor_msgs/PointCloud", "sensor_msgs/LaserScan", "nav_msgs/OccupancyGrid",
                        "sensor_msgs/CameraInfo", "visualization_msgs/MarkerArray"})
"""ROS message types listed with their rates but never unpacked: images, scans, point clouds, maps
and markers are none of the bench's channels, and unpacking them would take longer than the
rest of a bag."""

MAX_ARRAY = 64
"""A numeric array field longer than this is left out (an image's bytes, a scan's ranges); the
bench's channels are vectors, quaternions, 3x3 / 6x6 covariances (36) and a few motors."""

_ULOG_MAGIC = b"ULog\x01\x12\x35"
_ROSBAG1_MAGIC = b"#ROSBAG V2.0"
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"


@dataclass(frozen=True)
class Topic:
    """One topic (ULog message instance, ROS connection, the CSV's columns) of a log.

    Attributes
    ----------
    name : str
        The topic's name (``sensor_combined``, ``/mavros/imu/data``, ``csv``).
    type : str
        Its message type (the ULog format name, ``sensor_msgs/msg/Imu``, ``csv``).
    instance : int
        The ULog ``multi_id``; 0 for ROS and CSV.
    t : numpy.ndarray
        Time of each message, s since :attr:`Log.origin_s`, never decreasing.
    fields : dict of str to numpy.ndarray
        Each field's values, one per message (float64; booleans and integers as numbers).
    """

    name: str
    type: str
    instance: int
    t: np.ndarray
    fields: dict[str, np.ndarray] = field(repr=False)

    @property
    def count(self) -> int:
        """Number of messages."""
        return int(self.t.size)

    @property
    def rate_hz(self) -> float:
        """Mean message rate over the topic's span, Hz, gaps included (as Flight Review counts it; nan
        with fewer than two messages or no time between them)."""
        span = float(self.t[-1] - self.t[0]) if self.t.size >= 2 else 0.0
        return (self.t.size - 1) / span if span > 0 else math.nan

    def gaps(self, periods: float = GAP_PERIODS) -> tuple[float, int]:
        """The largest interval between messages, s, and how many exceed ``periods`` median periods."""
        if self.t.size < 2:
            return math.nan, 0
        dt = np.diff(self.t)
        period = float(np.median(dt))
        return float(dt.max()), int(np.count_nonzero(dt > periods * period)) if period > 0 else 0

    def field(self, name: str, log: Log | None = None) -> np.ndarray:
        """The values of field ``name``; ArqError naming the topic and the fields it has if absent."""
        try:
            return self.fields[name]
        except KeyError:
            where = f"{log.path}: " if log is not None else ""
            have = ", ".join(list(self.fields)[:12]) + (", ..." if len(self.fields) > 12 else "")
            raise ArqError(f"{where}topic {self.name!r} ({self.type}) has no field {name!r} (it has: {have})") from None


@dataclass(frozen=True)
class Log:
    """A robot's log: its topics on one clock.

    Attributes
    ----------
    path : pathlib.Path
        The file (or ROS 2 bag folder) read.
    format : str
        ``ulog``, ``rosbag1``, ``rosbag2`` or ``csv``.
    origin_s : float
        The absolute time of t = 0, s (since boot for ULog, the Unix epoch for ROS, the CSV's
        own zero).
    topics : tuple of Topic
        Every topic with at least one message, sorted by name and instance.
    notes : tuple of str
        What the reader noticed but tolerated (a ULog cut inside its data).
    """

    path: Path
    format: str
    origin_s: float
    topics: tuple[Topic, ...]
    notes: tuple[str, ...] = ()

    @property
    def span_s(self) -> tuple[float, float]:
        """First and last time stamp over all topics, s."""
        return (min(float(t.t[0]) for t in self.topics), max(float(t.t[-1]) for t in self.topics))

    def find(self, name: str, instance: int = 0) -> Topic | None:
        """The topic ``name`` (and ULog instance), or None."""
        for topic in self.topics:
            if topic.name == name and topic.instance == instance:
                return topic
        return None

    def topic(self, name: str, instance: int = 0) -> Topic:
        """The topic ``name`` (and instance); ArqError naming the file if the log has none."""
        found = self.find(name, instance)
        if found is None:
            raise ArqError(f"{self.path}: no topic {name!r}" + (f" instance {instance}" if instance else "")
                           + f" in this {self.format} log")
        return found

    def of_type(self, msgtype: str) -> list[Topic]:
        """The topics of message type ``msgtype`` (``sensor_msgs/msg/Imu``; ``sensor_msgs/Imu`` matches too)."""
        want = _norm_type(msgtype)
        return [t for t in self.topics if _norm_type(t.type) == want]


def _norm_type(msgtype: str) -> str:
    parts = msgtype.split("/")
    return f"{parts[0]}/{parts[-1]}" if len(parts) == 3 and parts[1] == "msg" else msgtype


def read_log(path: str | Path, *, time_column: str | None = None) -> Log:
    """Read the log at ``path`` (ULog, ROS 1 bag, ROS 2 bag folder / ``.db3`` / ``.mcap``, CSV).

    Parameters
    ----------
    path : str or pathlib.Path
        The log file, or a ROS 2 bag's folder.
    time_column : str, optional
        A CSV's time column (default: the first of :data:`CSV_TIME_COLUMNS` it has).

    Returns
    -------
    Log

    Raises
    ------
    ArqError
        One line naming the file (and topic) and the reason (see the module's docstring).
    """
    path = Path(path)
    if not path.exists():
        raise ArqError(f"{path}: no such file or folder")
    kind = _format_of(path)
    if kind == "ulog":
        return _checked(_read_ulog(path))
    if kind in ("rosbag1", "rosbag2"):
        return _checked(_read_rosbag(path, kind))
    return _checked(_read_csv(path, time_column))


def _format_of(path: Path) -> str:
    if path.is_dir():
        if (path / "metadata.yaml").exists() or any(path.glob("*.mcap")) or any(path.glob("*.db3")):
            return "rosbag2"
        raise ArqError(f"{path}: a folder that is not a ROS 2 bag (no metadata.yaml, .db3 or .mcap in it)")
    if path.stat().st_size == 0:
        raise ArqError(f"{path}: empty file")
    with path.open("rb") as fh:
        head = fh.read(16)
    if head.startswith(_ULOG_MAGIC[:4]):
        return "ulog"
    if head.startswith(_ROSBAG1_MAGIC):
        return "rosbag1"
    if head.startswith(_MCAP_MAGIC) or head.startswith(_SQLITE_MAGIC):
        return "rosbag2"
    suffix = path.suffix.lower()
    if suffix in (".ulg", ".bag", ".mcap", ".db3"):
        raise ArqError(f"{path}: not a {suffix[1:]} file (its first bytes are not that format's signature)")
    return "csv"


def _checked(log: Log) -> Log:
    if not log.topics:
        raise ArqError(f"{log.path}: no messages in this {log.format} log")
    for topic in log.topics:
        dt = np.diff(topic.t)
        if dt.size and dt.min() < 0:
            i = int(np.argmin(dt))
            raise ArqError(f"{log.path}: topic {topic.name!r}: time goes backwards at {topic.t[i]:.6f} s "
                           f"(message {i + 1}, by {-dt[i]:.6f} s)")
        if not np.all(np.isfinite(topic.t)):
            raise ArqError(f"{log.path}: topic {topic.name!r}: a time stamp that is not a number")
    return log


def _read_ulog(path: Path) -> Log:
    from pyulog import ULog

    said = io.StringIO()  # pyulog prints what it finds damaged on stdout: keep it off the command's output
    try:
        with contextlib.redirect_stdout(said):
            ulog = ULog(str(path))
    except Exception as exc:  # pyulog raises bare exceptions on a cut header or definitions
        raise ArqError(f"{path}: not a readable ULog (truncated or damaged before its data: "
                       f"{type(exc).__name__}: {exc})") from None
    damage = " ".join(said.getvalue().split())
    if not any(d.data["timestamp"].size for d in ulog.data_list):
        how = "cut in its header or message definitions" if "definition" in damage else "no data messages"
        raise ArqError(f"{path}: a ULog with no data to read ({how}: truncated?)")
    origin_us = int(ulog.start_timestamp)
    topics, unset = [], []
    for d in ulog.data_list:
        ts = d.data["timestamp"].astype(np.int64)
        keep = ts > 0  # PX4 publishes a message with timestamp 0 when it was never set: no time at all
        if not keep.all():
            unset.append(d.name)
        if not keep.any():
            continue
        t = (ts[keep] - origin_us) * 1e-6
        fields = {k: np.asarray(v, dtype=np.float64)[keep] for k, v in d.data.items() if k != "timestamp"}
        topics.append(Topic(d.name, d.name, int(d.multi_id), t, fields))
    topics.sort(key=lambda x: (x.name, x.instance))
    cut = _ulog_cut_at(path)
    notes = [f"truncated: the last message (at byte {cut} of {path.stat().st_size}) is cut; read up to the "
             f"last whole one ({max(float(t.t[-1]) for t in topics):.3f} s)"] if cut is not None else []
    notes += [f"pyulog reports damaged data ({damage or 'a cut or corrupt message'}): read up to it"] \
        if ulog.file_corruption or damage else []
    if unset:
        notes.append(f"messages with timestamp 0 (never set) left out: {', '.join(sorted(set(unset)))}")
    return Log(path, "ulog", origin_us * 1e-6, tuple(topics), tuple(notes))


_ULOG_TYPES = frozenset(b"BFIMPQAaRDLCSOei")


def _ulog_cut_at(path: Path) -> int | None:
    """The byte offset of a ULog's last message if the file ends inside it (a cut file), else None.

    Every ULog message after the 16-byte file header is ``uint16 size, uint8 type, payload``:
    walking the chain of sizes finds where the last one would end. A chain that meets an unknown
    type (appended data, a damaged file) says nothing (None): pyulog's own check applies.
    """
    data = path.read_bytes()
    pos, n = 16, len(data)
    while pos + 3 <= n:
        size, kind = int.from_bytes(data[pos:pos + 2], "little"), data[pos + 2]
        if kind not in _ULOG_TYPES:
            return None
        if pos + 3 + size > n:
            return pos
        pos += 3 + size
    return pos if pos < n else None


def _bag_paths(path: Path, kind: str) -> Path:
    """The path rosbags opens: the bag folder of a ``.db3`` / ``.mcap`` that has its metadata.yaml beside it."""
    if kind == "rosbag2" and path.is_file() and (path.parent / "metadata.yaml").exists():
        return path.parent
    return path


def _read_rosbag(path: Path, kind: str) -> Log:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if kind == "rosbag1" else Stores.ROS2_HUMBLE)
    series: dict[int, tuple] = {}
    notes = []
    try:
        with AnyReader([_bag_paths(path, kind)], default_typestore=store) as reader:
            conns = {c.id: c for c in reader.connections}
            unknown = sorted({c.msgtype for c in conns.values() if c.msgtype not in reader.typestore.types})
            if unknown:
                notes.append(f"message types without a definition (not in the bag nor in the standard messages), "
                             f"their topics left out: {', '.join(unknown)}")
            for conn, bag_ns, raw in reader.messages([c for c in conns.values() if c.msgtype not in unknown]):
                entry = series.setdefault(conn.id, ([], [], {}, set()))
                entry[0].append(bag_ns)
                if _norm_type(conn.msgtype) in BULK_TYPES:
                    entry[1].append(None)  # listed with its rate, never unpacked
                    continue
                msg = reader.deserialize(raw, conn.msgtype)
                entry[1].append(_stamp(msg))
                flat: dict[str, float] = {}
                _flatten(msg, "", flat)
                cols, ragged = entry[2], entry[3]
                n = len(entry[0]) - 1
                for k in set(cols) - set(flat):
                    ragged.add(k)
                for k, v in flat.items():
                    if k in ragged:
                        continue
                    col = cols.get(k)
                    if col is None:
                        if n:
                            ragged.add(k)
                            continue
                        cols[k] = col = []
                    col.append(v)
    except ArqError:
        raise
    except Exception as exc:  # rosbags' own errors on a cut or foreign file
        raise ArqError(f"{path}: not a readable ROS bag ({type(exc).__name__}: {exc})") from None
    if not series:
        raise ArqError(f"{path}: no messages in this ROS bag")
    use_header = {cid: all(s is not None and s > 0 for s in e[1]) for cid, e in series.items()}
    starts = [(min(e[1]) if use_header[cid] else min(e[0]) * 1e-9) for cid, e in series.items()]
    origin = min(starts)
    topics = []
    for cid, (bag_ns, stamps, cols, ragged) in series.items():
        conn = conns[cid]
        t_abs = np.asarray(stamps, dtype=np.float64) if use_header[cid] else np.asarray(bag_ns, np.float64) * 1e-9
        fields = {k: np.asarray(v, dtype=np.float64) for k, v in cols.items() if k not in ragged}
        topics.append(Topic(conn.topic, conn.msgtype, 0, t_abs - origin, fields))
    topics.sort(key=lambda x: (x.name, x.instance))
    return Log(path, kind, origin, tuple(topics), tuple(notes))


def _stamp(msg) -> float | None:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _flatten(value, prefix: str, out: dict[str, float]) -> None:
    """Numbers of a rosbags message, by dotted name (strings and variable sequences of messages skipped)."""
    if isinstance(value, (bool, int, float, np.integer, np.floating, np.bool_)):
        out[prefix] = float(value)
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf" and value.size <= MAX_ARRAY:
            for i, v in enumerate(value.ravel()):
                out[f"{prefix}[{i}]"] = float(v)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _flatten(v, f"{prefix}[{i}]", out)
    elif hasattr(value, "__dataclass_fields__"):
        if hasattr(value, "sec") and hasattr(value, "nanosec") and len(value.__dataclass_fields__) == 2:
            out[prefix] = float(value.sec) + 1e-9 * float(value.nanosec)  # a time stamp, s
            return
        for name in value.__dataclass_fields__:
            if name.startswith("__"):
                continue
            _flatten(getattr(value, name), f"{prefix}.{name}" if prefix else name, out)


def _read_csv(path: Path, time_column: str | None) -> Log:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(row for row in fh if row.strip() and not row.lstrip().startswith("#")))
    except UnicodeDecodeError:
        raise ArqError(f"{path}: not a text CSV file (and not a ULog or ROS bag)") from None
    if len(rows) < 2:
        raise ArqError(f"{path}: a CSV needs a header row of column names and at least one row of data")
    header = [h.strip() for h in rows[0]]
    lower = {h.lower(): i for i, h in enumerate(header)}
    if time_column is not None:
        if time_column not in header:
            raise ArqError(f"{path}: no time column {time_column!r} (columns: {', '.join(header)})")
        ti = header.index(time_column)
    else:
        found = [lower[c] for c in CSV_TIME_COLUMNS if c in lower]
        if not found:
            raise ArqError(f"{path}: no time column (one of {', '.join(CSV_TIME_COLUMNS)}, or name it in the "
                           f"mapping's time_column; columns: {', '.join(header)})")
        ti = found[0]
    name = header[ti].lower()
    scale = 1e-3 if name.endswith("_ms") else 1e-6 if name.endswith("_us") else 1e-9 if name.endswith("_ns") else 1.0
    data = np.full((len(rows) - 1, len(header)), np.nan)
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ArqError(f"{path}: line {r} has {len(row)} values, the header {len(header)} (a cut file?)")
        for c, cell in enumerate(row):
            cell = cell.strip()
            if cell:
                try:
                    data[r - 2, c] = float(cell)
                except ValueError:
                    if c == ti:
                        raise ArqError(f"{path}: line {r}: time {cell!r} is not a number") from None
    t_abs = data[:, ti] * scale
    origin = float(np.nanmin(t_abs)) if np.isfinite(t_abs).any() else 0.0
    fields = {h: data[:, i] for i, h in enumerate(header) if i != ti}
    return Log(path, "csv", origin, (Topic("csv", "csv", 0, t_abs - origin, fields),))
