"""`telemoma export` on bad input: a clear message naming the file, and nothing half-written left."""

import os
import shutil
import subprocess

import pytest

from conftest import VENV_BIN
from record_dry import record_dry

TELEMOMA = os.path.join(VENV_BIN, "telemoma")


@pytest.fixture(scope="module")
def episodes(tmp_path_factory):
    d = tmp_path_factory.mktemp("dry")
    record_dry(str(d / "tiago"), ["success", "failure"], ticks=40)
    record_dry(str(d / "fetch"), ["success"], robot="fetch", ticks=40)
    return d


def export(*args):
    return subprocess.run([TELEMOMA, "export", *args], capture_output=True, text=True, timeout=120)


def _nothing_written(out_dir):
    return [f for f in os.listdir(out_dir) if f.startswith(".export-") or f.startswith("out")] == []


def test_low_dim_export_of_dry_episodes(episodes, tmp_path):
    import h5py

    out = tmp_path / "out.hdf5"
    p = export(str(episodes / "tiago"), "--format", "robomimic", "--out", str(out), "--no-images",
               "--parts", "arms,grippers,base,torso,head", "--action", "absolute")
    assert p.returncode == 0, p.stderr
    with h5py.File(out) as f:
        env = f["data"].attrs["env_args"]
        assert '"action_mode": "absolute"' in env
        assert f["data/demo_0/actions"].shape[1] == 2 * (7 + 1) + 3 + 1 + 2


@pytest.mark.parametrize("content,needle", [(b"", "empty file"), (b"#ROSBAG V2.0\ngarbage" * 10, "not a readable")])
def test_empty_or_corrupt_bag(tmp_path, content, needle):
    bad = tmp_path / "episode_0001.bag"
    bad.write_bytes(content)
    p = export(str(bad), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"))
    assert p.returncode == 1 and str(bad) in p.stderr and needle in p.stderr
    assert _nothing_written(tmp_path)


def test_truncated_episode(episodes, tmp_path):
    src = episodes / "tiago" / "episode_0001.bag"
    cut = tmp_path / "episode_0001.bag"
    cut.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    p = export(str(cut), "--format", "lerobot", "--out", str(tmp_path / "out"))
    assert p.returncode == 1 and str(cut) in p.stderr and "record repair" in p.stderr
    assert _nothing_written(tmp_path)


def test_episodes_of_two_robots_or_of_another_robot(episodes, tmp_path):
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    shutil.copy(episodes / "tiago" / "episode_0001.bag", mixed / "episode_0001.bag")
    shutil.copy(episodes / "fetch" / "episode_0001.bag", mixed / "episode_0002.bag")
    p = export(str(mixed), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"), "--no-images")
    assert p.returncode == 1 and "episode_0002.bag" in p.stderr and "'fetch'" in p.stderr
    p = export(str(episodes / "tiago"), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"),
               "--robot", "hsr")
    assert p.returncode == 1 and "episode_0001.bag" in p.stderr and "'tiago'" in p.stderr
    assert _nothing_written(tmp_path)


def test_config_that_does_not_match(episodes, tmp_path):
    p = export(str(episodes / "tiago"), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"),
               "--config", "only_vr.yaml", "--no-images")
    assert p.returncode == 1 and "episode_0001.bag" in p.stderr and "only_vr.yaml" in p.stderr


def test_episodes_without_camera_frames_need_no_images(episodes, tmp_path):
    p = export(str(episodes / "tiago"), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"))
    assert p.returncode == 1 and "no frames on /xtion/rgb/image_raw/compressed" in p.stderr
    assert _nothing_written(tmp_path)


def test_nothing_to_export_and_bad_options(episodes, tmp_path):
    d = tmp_path / "only_failures"
    d.mkdir()
    shutil.copy(episodes / "tiago" / "episode_0002.bag", d / "episode_0002.bag")
    p = export(str(d), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"))
    assert p.returncode == 1 and "no episode to export" in p.stderr
    p = export(str(d), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"), "--include", "maybe")
    assert p.returncode == 1 and "unknown outcome" in p.stderr
    p = export(str(d), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"), "--image-size", "big")
    assert p.returncode == 1 and "WxH" in p.stderr
    p = export(str(tmp_path / "missing"), "--format", "robomimic", "--out", str(tmp_path / "out.hdf5"))
    assert p.returncode == 1 and "no such file or directory" in p.stderr
