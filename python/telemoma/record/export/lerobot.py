"""The LeRobot dataset v3.0 layout (lerobot/datasets/utils.py, lerobot_dataset.py), written with
pyarrow and PyAV:

    meta/info.json                                 codebase_version v3.0, fps, features, paths, totals
    meta/stats.json                                per-feature min/max/mean/std/count/quantiles
    meta/tasks.parquet                             task (pandas index) -> task_index
    meta/episodes/chunk-000/file-000.parquet       one row per episode: length, data/video file and
                                                   index/timestamp ranges, per-episode stats
    data/chunk-000/file-000.parquet                one row per frame: action, observation.state,
                                                   timestamp, frame_index, episode_index, index, task_index
    videos/<key>/chunk-000/file-000.mp4            each camera, all episodes back to back (H.264)

Depth goes into a video too (LeRobot has no 16-bit video): grey levels = depth clipped to
DEPTH_MAX_MM, 255 = DEPTH_MAX_MM (feature info `video.is_depth_map`, `depth_max_mm`).
Camera columns are decoded and encoded chunk by chunk (an episode's images are never all in memory);
the frame table is written as it goes, one parquet row group per ROW_GROUP rows (pyarrow's
ParquetWriter, the same schema a single write_table gave), so no episode's columns are collected in
Python lists. Written into a temporary directory next to DIR and renamed at the end.
"""

import json
import os
import shutil
import tempfile
from fractions import Fraction
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import cancel
from .images import sample_rows
from .progress import Progress
from .rows import Rows

CODEBASE_VERSION = "v3.0"
DEPTH_MAX_MM = 5000.0
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
CHUNK = "chunk-000/file-000"
ROW_GROUP = 4096  # frame-table rows per parquet row group (~0.3 MB of the default 17-D action + state)


def _stats(x: np.ndarray, image: bool = False) -> Dict[str, Any]:
    if image:  # (N, H, W, 3) uint8 -> per channel in [0, 1], shape (3, 1, 1)
        v = x.reshape(-1, x.shape[-1]).astype(np.float64) / 255.0
        f = lambda a: a.reshape(-1, 1, 1).tolist()  # noqa: E731
    else:
        v = x.astype(np.float64)
        f = lambda a: a.tolist()  # noqa: E731
    out = {"min": f(v.min(0)), "max": f(v.max(0)), "mean": f(v.mean(0)), "std": f(v.std(0)), "count": [len(x)]}
    for q in QUANTILES:
        out[f"q{int(q * 100):02d}"] = f(np.quantile(v, q, axis=0))
    return out


def _agg(stats: List[Dict[str, Any]], counts: List[int]) -> Dict[str, Any]:
    w = np.asarray(counts, dtype=float)
    mean = np.average([np.asarray(s["mean"]) for s in stats], axis=0, weights=w)
    ex2 = np.average([np.asarray(s["std"]) ** 2 + np.asarray(s["mean"]) ** 2 for s in stats], axis=0, weights=w)
    out = {"min": np.min([np.asarray(s["min"]) for s in stats], axis=0).tolist(),
           "max": np.max([np.asarray(s["max"]) for s in stats], axis=0).tolist(),
           "mean": mean.tolist(), "std": np.sqrt(np.maximum(ex2 - mean ** 2, 0)).tolist(), "count": [int(w.sum())]}
    for q in QUANTILES:
        k = f"q{int(q * 100):02d}"
        out[k] = np.average([np.asarray(s[k]) for s in stats], axis=0, weights=w).tolist()
    return out


def _video_frames(key: str, arr: np.ndarray) -> np.ndarray:
    if arr.shape[-1] == 3:
        return arr
    g = np.clip(arr[..., 0].astype(np.float64) / DEPTH_MAX_MM * 255.0, 0, 255).astype(np.uint8)
    return np.repeat(g[..., None], 3, axis=-1)


class _Video:
    def __init__(self, path: str, fps: int, width: int, height: int) -> None:
        import av

        if width % 2 or height % 2:
            raise ValueError(f"video frames must have even sizes for yuv420p, got {width}x{height}")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self.fps = fps
        self.container = av.open(path, "w")
        codec = "libx264" if "libx264" in av.codecs_available else "mpeg4"
        self.stream = self.container.add_stream(codec, rate=fps)
        self.stream.width, self.stream.height, self.stream.pix_fmt = width, height, "yuv420p"
        if codec == "libx264":
            self.stream.options = {"crf": "23", "g": "2", "preset": "veryfast"}
        self.codec = codec
        self.n = 0

    def add(self, frames: np.ndarray) -> None:
        import av

        for img in frames:
            fr = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
            fr.pts, fr.time_base = self.n, Fraction(1, self.fps)
            self.n += 1
            for pkt in self.stream.encode(fr):
                self.container.mux(pkt)

    def close(self) -> None:
        for pkt in self.stream.encode():
            self.container.mux(pkt)
        self.container.close()


def _encode_column(video: "_Video", key: str, col: Any, progress: Optional[Progress]) -> np.ndarray:
    """Encode an episode's image column chunk by chunk (never all its frames in memory); returns the
    sampled frames (about 100) its statistics are computed from."""
    keep = set(sample_rows(len(col)))
    samples = []
    for a, arr in col.chunks():
        frames = _video_frames(key, arr)
        video.add(frames)
        samples.extend(frames[i - a] for i in range(a, a + len(arr)) if i in keep)
        if progress is not None:
            progress.advance(len(arr))
    col.close()
    return np.stack(samples)


def _data_schema(na: int, ns: int) -> Any:
    import pyarrow as pa

    return pa.schema([("action", pa.list_(pa.float32(), na)), ("observation.state", pa.list_(pa.float32(), ns)),
                      ("timestamp", pa.float32()), ("frame_index", pa.int64()), ("episode_index", pa.int64()),
                      ("index", pa.int64()), ("task_index", pa.int64())])


def _write_frames(writer: Any, action: np.ndarray, state: np.ndarray, ts: np.ndarray, episode: int, start: int,
                  task: int) -> None:
    """One episode's frame rows, ROW_GROUP at a time, straight from its arrays (no Python lists)."""
    import pyarrow as pa

    def fixed(a: np.ndarray) -> Any:
        a = np.ascontiguousarray(a, dtype=np.float32)
        return pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1)), a.shape[1])

    for a in range(0, len(action), ROW_GROUP):
        b = min(a + ROW_GROUP, len(action))
        frame = np.arange(a, b, dtype=np.int64)
        writer.write_table(pa.Table.from_arrays(
            [fixed(action[a:b]), fixed(state[a:b]), pa.array(ts[a:b]), pa.array(frame),
             pa.array(np.full(b - a, episode, np.int64)), pa.array(frame + start),
             pa.array(np.full(b - a, task, np.int64))], schema=writer.schema))


def _tasks_table(tasks: List[str]) -> Any:
    import pyarrow as pa

    meta = {"index_columns": ["task"], "column_indexes": [],
            "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                         "numpy_type": "int64", "metadata": None},
                        {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object",
                         "metadata": None}],
            "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.0"}
    t = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks, pa.string())})
    return t.replace_schema_metadata({b"pandas": json.dumps(meta).encode()})


def write_lerobot(out_dir: str, episodes: Sequence[Any], rows: Sequence[Rows], fps: int, robot: str,
                  extra_info: Dict[str, Any], progress: Optional[Progress] = None) -> Dict[str, Any]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    out_dir = os.path.abspath(out_dir)
    if os.path.exists(out_dir):
        raise FileExistsError(f"{out_dir} exists: choose a new --out directory (nothing was written)")
    parent = os.path.dirname(out_dir)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=".export-", dir=parent)
    data_writer = None
    try:
        r0 = rows[0]
        low = [k for k, v in r0.obs.items() if v.ndim == 2]
        cams = [k for k, v in r0.obs.items() if v.ndim == 4]
        state_names = [f"{k}.{i}" for k in low for i in range(r0.obs[k].shape[1])]
        act_names = [f"{b['name']}.{d}" for b in r0.layout for d in b["dims"]]  # type: ignore[union-attr]
        features: Dict[str, Any] = {
            "action": {"dtype": "float32", "shape": [len(act_names)], "names": act_names},
            "observation.state": {"dtype": "float32", "shape": [len(state_names)], "names": state_names},
        }
        videos = {}
        for k in cams:
            _, h, w, _ = r0.obs[k].shape
            vkey = f"observation.images.{k}"
            videos[k] = _Video(os.path.join(tmp, "videos", vkey, CHUNK + ".mp4"), fps, w, h)
            features[vkey] = {"dtype": "video", "shape": [h, w, 3], "names": ["height", "width", "channels"],
                              "info": {"video.height": h, "video.width": w, "video.codec": "h264",
                                       "video.pix_fmt": "yuv420p", "video.is_depth_map": k.endswith("_depth"),
                                       "video.fps": fps, "video.channels": 3, "has_audio": False}}
            if k.endswith("_depth"):
                features[vkey]["info"]["depth_max_mm"] = DEPTH_MAX_MM
        for k, spec in (("timestamp", "float32"), ("frame_index", "int64"), ("episode_index", "int64"),
                        ("index", "int64"), ("task_index", "int64")):
            features[k] = {"dtype": spec, "shape": [1], "names": None}
        tasks: List[str] = []
        os.makedirs(os.path.join(tmp, "data", "chunk-000"))
        data_writer = pq.ParquetWriter(os.path.join(tmp, "data", CHUNK + ".parquet"),
                                  _data_schema(len(act_names), len(state_names)))
        ep_rows: List[Dict[str, Any]] = []
        all_stats: Dict[str, List[Dict[str, Any]]] = {}
        start = 0
        for e, (ep, r) in enumerate(zip(episodes, rows)):
            n = len(r.actions)
            task = str(ep.meta.get("task") or "") or "teleoperation"
            if task not in tasks:
                tasks.append(task)
            state = np.concatenate([r.obs[k] for k in low], axis=1).astype(np.float32)
            ts = (np.arange(n) / fps).astype(np.float32)
            _write_frames(data_writer, r.actions, state, ts, e, start, tasks.index(task))
            row: Dict[str, Any] = {"episode_index": e, "tasks": [task], "length": n, "data/chunk_index": 0,
                                   "data/file_index": 0, "dataset_from_index": start, "dataset_to_index": start + n}
            st = {"action": _stats(r.actions), "observation.state": _stats(state),
                  "timestamp": _stats(ts[:, None]), "frame_index": _stats(np.arange(n)[:, None]),
                  "episode_index": _stats(np.full((n, 1), e)), "index": _stats(np.arange(start, start + n)[:, None]),
                  "task_index": _stats(np.full((n, 1), tasks.index(task)))}
            if progress is not None:
                progress.start(e + 1, os.path.basename(ep.path), n, n * len(cams))
            for k in cams:
                v = videos[k]
                vkey = f"observation.images.{k}"
                row[f"videos/{vkey}/chunk_index"] = 0
                row[f"videos/{vkey}/file_index"] = 0
                row[f"videos/{vkey}/from_timestamp"] = v.n / fps
                st[vkey] = _stats(_encode_column(v, k, r.obs[k], progress), image=True)
                row[f"videos/{vkey}/to_timestamp"] = v.n / fps
            if progress is not None:
                progress.finish()
            row["meta/episodes/chunk_index"] = 0
            row["meta/episodes/file_index"] = 0
            for fk, s in st.items():
                all_stats.setdefault(fk, []).append(s)
                for sk, sv in s.items():
                    row[f"stats/{fk}/{sk}"] = np.asarray(sv, dtype=np.float64).ravel().tolist()
            row["telemoma/source_bag"] = os.path.basename(ep.path)
            row["telemoma/outcome"] = ep.outcome
            row["telemoma/flags"] = json.dumps(ep.meta.get("flags") or [])
            ep_rows.append(row)
            start += n
        for v in videos.values():
            v.close()
        data_writer.close()
        os.makedirs(os.path.join(tmp, "meta", "episodes", "chunk-000"))
        pq.write_table(pa.Table.from_pylist(ep_rows), os.path.join(tmp, "meta", "episodes", CHUNK + ".parquet"))
        pq.write_table(_tasks_table(tasks), os.path.join(tmp, "meta", "tasks.parquet"))
        counts = [len(r.actions) for r in rows]
        stats = {k: _agg(v, counts) for k, v in all_stats.items()}
        with open(os.path.join(tmp, "meta", "stats.json"), "w", encoding="utf-8") as f:
            json.dump(stats, f, indent=2)
        info = {"codebase_version": CODEBASE_VERSION, "robot_type": robot, "total_episodes": len(rows),
                "total_frames": start, "total_tasks": len(tasks), "chunks_size": 1000, "data_files_size_in_mb": 100,
                "video_files_size_in_mb": 200, "fps": fps, "splits": {"train": f"0:{len(rows)}"},
                "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
                "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4" if cams else None,
                "features": features, "telemoma": extra_info}
        with open(os.path.join(tmp, "meta", "info.json"), "w", encoding="utf-8") as f:
            json.dump(info, f, indent=4)
        cancel.check()  # a SIGTERM whose exception a finaliser swallowed
        os.replace(tmp, out_dir)
    except BaseException:
        if data_writer is not None and data_writer.is_open:
            data_writer.close()
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"dir": out_dir, "episodes": len(rows), "frames": start}
