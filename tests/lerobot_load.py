"""Run by tests/test_export_lerobot.py in the LeRobot environment: opens DIR with LeRobotDataset and
prints what it read as JSON (one frame per episode, decoded from the MP4s)."""

import json
import sys

from lerobot.datasets.lerobot_dataset import LeRobotDataset

ds = LeRobotDataset("telemoma/export-check", root=sys.argv[1], video_backend="torchcodec")
out = {"len": len(ds), "fps": ds.fps, "episodes": ds.meta.total_episodes, "camera_keys": ds.meta.camera_keys,
       "items": []}
for ep in range(ds.meta.total_episodes):
    row = ds.meta.episodes[ep]
    item = ds[int(row["dataset_from_index"]) + 1]
    out["items"].append({k: (list(v.shape), str(v.dtype)) if hasattr(v, "shape") else v for k, v in item.items()})
print(json.dumps(out))
