"""Checks a directory against the LeRobot dataset v3.0 layout as LeRobot's own loader reads it
(lerobot/datasets/utils.py and lerobot_dataset.py of lerobot 0.4.x: paths, info.json keys, the
episodes/tasks/data parquet columns, videos whose frame k sits at k/fps). Used where the real
loader cannot be installed; test_export_lerobot.py also opens a dataset with LeRobotDataset itself
when a LeRobot environment is present."""

import json
import os
from typing import Any, Dict

import numpy as np

INFO_KEYS = {"codebase_version", "robot_type", "total_episodes", "total_frames", "total_tasks", "chunks_size",
             "data_files_size_in_mb", "video_files_size_in_mb", "fps", "splits", "data_path", "video_path",
             "features"}
DEFAULT_FEATURES = {"timestamp": "float32", "frame_index": "int64", "episode_index": "int64", "index": "int64",
                    "task_index": "int64"}
EPISODE_COLUMNS = {"episode_index", "tasks", "length", "data/chunk_index", "data/file_index", "dataset_from_index",
                   "dataset_to_index", "meta/episodes/chunk_index", "meta/episodes/file_index"}


def check_lerobot_v3(root: str) -> Dict[str, Any]:
    import av
    import pyarrow as pa
    import pyarrow.parquet as pq

    with open(os.path.join(root, "meta", "info.json")) as f:
        info = json.load(f)
    assert INFO_KEYS <= set(info), INFO_KEYS - set(info)
    assert info["codebase_version"] == "v3.0" and isinstance(info["fps"], int)
    feats = info["features"]
    for k, dt in DEFAULT_FEATURES.items():
        assert feats[k]["dtype"] == dt and feats[k]["shape"] == [1], k
    videos = [k for k, v in feats.items() if v["dtype"] == "video"]
    for k in videos:
        assert feats[k]["names"] == ["height", "width", "channels"] and len(feats[k]["shape"]) == 3
    # tasks: a pandas index of task strings with a task_index column
    tasks = pq.read_table(os.path.join(root, "meta", "tasks.parquet"))
    pmeta = json.loads(tasks.schema.metadata[b"pandas"])
    assert pmeta["index_columns"] and "task_index" in tasks.column_names
    assert tasks.column("task_index").to_pylist() == list(range(info["total_tasks"]))
    eps = pq.read_table(os.path.join(root, "meta", "episodes", "chunk-000", "file-000.parquet")).to_pylist()
    assert len(eps) == info["total_episodes"]
    data = pq.read_table(os.path.join(root, info["data_path"].format(chunk_index=0, file_index=0)))
    assert data.num_rows == info["total_frames"]
    for k, v in feats.items():
        if v["dtype"] == "video":
            continue
        col = data.schema.field(k).type
        arrow = {"float32": "float", "float64": "double"}.get(v["dtype"], v["dtype"])
        if v["shape"] == [1]:
            assert str(col) == arrow, (k, col)
        else:
            assert pa.types.is_fixed_size_list(col) and col.list_size == v["shape"][0], (k, col)
            assert str(col.value_type) == arrow, (k, col)
    ep_index = np.asarray(data.column("episode_index").to_pylist())
    ts = np.asarray(data.column("timestamp").to_pylist())
    fps = info["fps"]
    frames_per_video: Dict[str, int] = {}
    for e in eps:
        assert EPISODE_COLUMNS <= set(e), EPISODE_COLUMNS - set(e)
        lo, hi = e["dataset_from_index"], e["dataset_to_index"]
        assert hi - lo == e["length"] and np.all(ep_index[lo:hi] == e["episode_index"])
        np.testing.assert_allclose(ts[lo:hi], np.arange(e["length"]) / fps, atol=1e-4)
        for k in videos:
            fr, to = e[f"videos/{k}/from_timestamp"], e[f"videos/{k}/to_timestamp"]
            assert abs((to - fr) * fps - e["length"]) < 1e-6
    for k in videos:
        path = os.path.join(root, info["video_path"].format(video_key=k, chunk_index=0, file_index=0))
        with av.open(path) as c:
            s = c.streams.video[0]
            pts = [float(fr.pts * fr.time_base) for fr in c.decode(s)]
            h, w, _ = feats[k]["shape"]
            assert (s.height, s.width) == (h, w)
        frames_per_video[k] = len(pts)
        np.testing.assert_allclose(pts, np.arange(len(pts)) / fps, atol=1e-4)
        assert len(pts) == info["total_frames"]
    with open(os.path.join(root, "meta", "stats.json")) as f:
        stats = json.load(f)
    assert {"action", "observation.state"} <= set(stats)
    return info
