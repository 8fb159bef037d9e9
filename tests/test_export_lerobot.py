"""A LeRobot export opened by LeRobot's own loader (LeRobotDataset, lerobot 0.4.4), run in the separate
environment scripts/lerobot-env.sh builds (`make lerobot-env`; PyTorch is ~6 GB, so it is not part of
`make setup`). Without it the test skips, and test_record_session.py still checks the files against
the v3.0 layout LeRobot's loader reads (tests/lerobot_schema.py)."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import ROOT, VENV_BIN
from record_dry import record_dry

LEROBOT_PY = os.environ.get("TELEMOMA_LEROBOT_PYTHON") or os.path.join(ROOT, ".venv-lerobot", "bin", "python")




@pytest.mark.skipif(not os.path.exists(LEROBOT_PY),
                    reason="no LeRobot environment (run `make lerobot-env`, ~6 GB) - the layout is still checked "
                           "against LeRobot's v3.0 schema in test_record_session.py")
def test_lerobot_dataset_opens_the_export(tmp_path):
    d = str(tmp_path / "eps")
    record_dry(d, ["success", "success"], ticks=45, task="wave")
    out = tmp_path / "lr"
    p = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "export", d, "--format", "lerobot", "--out", str(out),
                        "--no-images", "--hz", "50"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    r = subprocess.run([LEROBOT_PY, os.path.join(ROOT, "tests", "lerobot_load.py"), str(out)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    info = json.loads((out / "meta" / "info.json").read_text())
    assert got["len"] == info["total_frames"] and got["episodes"] == 2 and got["fps"] == 50
    for item in got["items"]:
        assert item["action"] == [[17], "torch.float32"] and item["task"] == "wave"
    assert np.isfinite(info["features"]["observation.state"]["shape"][0])


@pytest.mark.skipif(not os.path.exists(LEROBOT_PY), reason="no LeRobot environment (run `make lerobot-env`)")
def test_lerobot_dataset_decodes_the_camera_videos(tmp_path, ros_node):
    """With camera streams: the recorded session of test_record_session.py's rig, exported and decoded."""
    from conftest import Processes
    from record_rig import record_session

    d = str(tmp_path / "eps")
    procs = Processes()
    try:
        record_session(procs, d, str(tmp_path / "scripted.yaml"), episode_s=1.5)
    finally:
        procs.stop_all()
    out = tmp_path / "lr"
    p = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "export", d, "--format", "lerobot", "--out", str(out),
                        "--hz", "30", "--image-size", "64x48"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    r = subprocess.run([LEROBOT_PY, os.path.join(ROOT, "tests", "lerobot_load.py"), str(out)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    item = got["items"][0]
    assert item["observation.images.head_image"] == [[3, 48, 64], "torch.float32"]
    assert item["observation.images.head_depth"] == [[3, 48, 64], "torch.float32"]
