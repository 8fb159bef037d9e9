"""A camera's image column of an exported episode, decoded chunk by chunk (never all at once).

Row k shows frame pick[k] (the newest frame at or before row k's tick, rows.py). The column knows
its shape and dtype from its first frame; `chunks(n)` decodes and resizes at most n rows at a time,
reading the compressed frames from the bag as it goes (framestream.BagFrames), and keeps one
decoded frame for rows that repeat it.
"""

from typing import Any, Iterator, List, Optional, Tuple

import numpy as np

from ..bagread import BagReadError, decode_color, decode_depth

CHUNK_BYTES = 16 * 1024 * 1024  # decoded bytes per chunk (at most two in memory: the one written, the next)


class ImageColumn:
    ndim = 4

    def __init__(self, path: str, frames: Any, pick: np.ndarray, depth: bool,
                 size: Optional[Tuple[int, int]]) -> None:
        self.path, self.frames, self.pick, self.depth, self.size = path, frames, np.asarray(pick), depth, size
        self._last: Tuple[int, Any] = (-1, None)
        first = self._frame(int(self.pick[0])) if len(self.pick) else np.zeros((1, 1, 1 if depth else 3), np.uint8)
        self.shape: Tuple[int, ...] = (len(self.pick),) + tuple(first.shape)
        self.dtype = first.dtype
        self.frames.close()  # no bag stays open between building the rows and writing them

    def __len__(self) -> int:
        return len(self.pick)

    @property
    def frame_bytes(self) -> int:
        return int(np.prod(self.shape[1:])) * self.dtype.itemsize

    def rows_per_chunk(self, budget: Optional[int] = None) -> int:
        return max(1, (budget or CHUNK_BYTES) // max(1, self.frame_bytes))

    def _frame(self, i: int) -> np.ndarray:
        if self._last[0] == i:
            return self._last[1]
        import cv2

        try:
            data = self.frames.data[i]
        except (StopIteration, ValueError, IndexError) as exc:
            raise BagReadError(f"{self.path}: camera frame {i} on {self.frames.topic} cannot be read ({exc})") from exc
        try:
            img = decode_depth(data) if self.depth else decode_color(data)
        except BagReadError as exc:
            raise BagReadError(f"{self.path}: {self.frames.topic} frame {i}: {exc}") from exc
        if self.size is not None and (img.shape[1], img.shape[0]) != self.size:
            img = cv2.resize(img, self.size, interpolation=cv2.INTER_NEAREST if self.depth else cv2.INTER_AREA)
        if self.depth:
            img = img[..., None]
        self._last = (i, img)
        return img

    def chunks(self, rows: Optional[int] = None) -> Iterator[Tuple[int, np.ndarray]]:
        """(first row, decoded rows) for consecutive chunks of at most `rows` rows."""
        n = rows or self.rows_per_chunk()
        for a in range(0, len(self.pick), n):
            picks = self.pick[a:a + n]
            out = np.empty((len(picks),) + self.shape[1:], self.dtype)  # filled in place: one chunk in memory
            for j, i in enumerate(picks.tolist()):
                img = self._frame(int(i))
                if img.shape != out.shape[1:]:
                    raise BagReadError(f"{self.path}: {self.frames.topic} frame {i} is {img.shape[1]}x{img.shape[0]}, "
                                       f"the episode's first {self.shape[2]}x{self.shape[1]} (use --image-size)")
                out[j] = img
            yield a, out

    def close(self) -> None:
        self.frames.close()


def sample_rows(n: int, most: int = 100) -> List[int]:
    """The rows whose images feed the per-episode statistics (every k-th, about `most`)."""
    return list(range(0, n, max(1, n // most)))
