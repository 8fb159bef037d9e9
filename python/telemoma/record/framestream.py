"""A camera topic's frames in one bag, read on demand (an export never holds an episode's images).

Opening reads every frame's header stamp straight from its serialised bytes (sensor_msgs/
CompressedImage starts with std_msgs/Header: seq, stamp.secs, stamp.nsecs) and drops the bytes; the
data of frame i is read when asked, by streaming forward through the bag (frames are asked for in
time order, so one pass serves a whole export; a step back restarts the pass).
"""

import struct
from typing import Any, Iterator, List, Optional, Tuple

import numpy as np

_HEADER = struct.Struct("<III")
_LEN = struct.Struct("<I")


def header_stamp(raw: bytes) -> float:
    """The header stamp (s) of a serialised message that starts with std_msgs/Header."""
    if len(raw) < 16:
        raise ValueError("message shorter than its header")
    _, sec, nsec = _HEADER.unpack_from(raw, 0)
    return sec + nsec * 1e-9


def compressed_image(raw: bytes) -> Tuple[str, bytes]:
    """(format, data) of a serialised sensor_msgs/CompressedImage."""
    off = 12
    (n,) = _LEN.unpack_from(raw, off)  # header.frame_id
    off += 4 + n
    (n,) = _LEN.unpack_from(raw, off)
    fmt = raw[off + 4:off + 4 + n].decode("utf-8", "replace")
    off += 4 + n
    (n,) = _LEN.unpack_from(raw, off)
    if off + 4 + n > len(raw):
        raise ValueError("truncated image data")
    return fmt, bytes(raw[off + 4:off + 4 + n])


class BagFrames:
    """Sequence-like: len(), [i] -> the compressed bytes of the i-th frame in stamp order."""

    def __init__(self, path: str, topic: str, open_reader: Any, connections: List[Any]) -> None:
        self.path, self.topic = path, topic
        self._open_reader, self._conns = open_reader, connections
        stamps: List[float] = []
        r = open_reader(path)
        try:
            for _, _, raw in r.messages(connections=connections):
                stamps.append(header_stamp(raw))
        finally:
            r.close()
        order = np.argsort(np.asarray(stamps), kind="stable")
        self.stamps = np.asarray(stamps, dtype=float)[order]
        self._order = order  # stamp order -> bag order
        self._reader: Any = None
        self._it: Optional[Iterator[Any]] = None
        self._cursor = 0  # bag-order index of the next message the iterator yields
        self._last: Tuple[int, bytes] = (-1, b"")
        self.passes = 0  # how many times the bag was streamed (1 for frames asked in order)

    def __len__(self) -> int:
        return len(self._order)

    def __getitem__(self, i: int) -> bytes:
        j = int(self._order[i])
        if self._last[0] == j:
            return self._last[1]
        if self._it is None or j < self._cursor:
            self.close()
            self._reader = self._open_reader(self.path)
            self._it = iter(self._reader.messages(connections=self._conns))
            self._cursor = 0
            self.passes += 1
        raw = b""
        while self._cursor <= j:
            _, _, raw = next(self._it)
            self._cursor += 1
        data = compressed_image(raw)[1]
        self._last = (j, data)
        return data

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
        self._reader, self._it = None, None
