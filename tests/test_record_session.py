"""Record a scripted session on the simulator (two episodes: success, failure), check the bags, export
both formats and read them back; replay the success into a fresh simulator."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import VENV_BIN
from record_rig import bags, record_session, start_sim
from telemoma.record import topics
from telemoma.record.bagread import read_episode, read_topics

TELEMOMA = os.path.join(VENV_BIN, "telemoma")
CAMS = ["/xtion/rgb/image_raw/compressed", "/xtion/depth/image_raw/compressedDepth"]


@pytest.fixture(scope="module")
def recording(tmp_path_factory, ros_master):
    import rospy

    from conftest import Processes

    if not rospy.core.is_initialized():
        rospy.init_node("telemoma_tests", anonymous=True, disable_signals=True)
    d = str(tmp_path_factory.mktemp("rec"))
    p = Processes()
    try:
        out = record_session(p, os.path.join(d, "eps"), os.path.join(d, "scripted.yaml"))
    finally:
        p.stop_all()
    return os.path.join(d, "eps"), out


def test_two_episodes_with_outcomes_metadata_and_streams(recording):
    d, out = recording
    assert bags(d) == ["episode_0001.bag", "episode_0002.bag"]
    assert "recorded 2 episode(s)" in out and "success" in out and "failure" in out
    e1 = read_episode(os.path.join(d, "episode_0001.bag"), CAMS)
    e2 = read_episode(os.path.join(d, "episode_0002.bag"), meta_only=True)
    assert (e1.outcome, e2.outcome) == ("success", "failure")
    m = e1.meta
    assert m["robot"] == "tiago" and m["task"] == "wave" and m["operator"] == "test rig"
    assert "scripted" in m["config_text"] and m["devices"][0]["kind"] == "scripted"
    assert m["software"] and m["end_wall"] > m["start_wall"]
    assert m["topics"][topics.ACTION]["messages"] == len(e1.actions) == m["ticks"]
    assert 0 < m["topics"][topics.ACTION]["rate_hz"] <= 100 * 1.1  # the machine's rate, paced at 100 Hz
    for t in CAMS:
        assert m["topics"][t]["messages"] > 20 and len(e1.cameras[t].data) > 20
    assert m["topics"]["/joint_states"]["messages"] > 20 and m["topics"]["/tf"]["messages"] > 20
    assert m["dropped"] == {} and "flags" in m
    # ticks: consecutive, monotonic, each action paired with its observation
    ticks = [a.tick for a in e1.actions]
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks)))
    assert [o.tick for o in e1.observations] == ticks
    assert np.all(np.diff(e1.stamps) > 0)
    assert {a.side for a in e1.observations[-1].arms} == {"left", "right"}
    assert e1.observations[-1].joint_names and len(e1.observations[-1].joint_positions) == len(
        e1.observations[-1].joint_names)
    # the arms moved as scripted (+x, +z)
    p0 = e1.observations[0].arms[0].pose.position
    p1 = e1.observations[-1].arms[0].pose.position
    assert p1.x - p0.x > 0.02 and p1.z - p0.z > 0.01


def test_raw_stream_and_episode_messages_are_typed(recording):
    d, _ = recording
    msgs = read_topics(os.path.join(d, "episode_0001.bag"), {topics.EPISODE: topics.EPISODE_TYPE})
    assert [m.outcome for _, m, _ in msgs] == ["recording", "success"]  # start, then final word


def _export(*args):
    return subprocess.run([TELEMOMA, "export", *args], capture_output=True, text=True, timeout=300)


def test_robomimic_export_reads_back(recording, tmp_path):
    import h5py

    d, _ = recording
    out = tmp_path / "demo.hdf5"
    p = _export(d, "--format", "robomimic", "--out", str(out), "--image-size", "64x48")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "episode" in p.stdout and "success" in p.stdout and "failure" not in p.stdout
    ep = read_episode(os.path.join(d, "episode_0001.bag"), CAMS)
    with h5py.File(out, "r") as f:
        data = f["data"]
        assert list(data.keys()) == ["demo_0"]  # the failure is not exported by default
        env = json.loads(data.attrs["env_args"])
        assert env["robot"] == "tiago" and sum(len(b["dims"]) for b in env["action_layout"]) == 17
        assert set(env) >= {"env_name", "type", "env_kwargs"}
        g = data["demo_0"]
        n = int(g.attrs["num_samples"])
        assert data.attrs["total"] == n == len(ep.actions) - g.attrs["trimmed_rows"]
        acts = g["actions"][()]
        assert acts.shape == (n, 17) and acts.dtype == np.float64
        assert g["rewards"].shape == (n,) and g["dones"][-1] == 1 and g["dones"][()].sum() == 1
        assert g["obs/head_image"].shape == (n, 48, 64, 3) and g["obs/head_image"].dtype == np.uint8
        assert g["obs/head_depth"].shape == (n, 48, 64, 1) and g["obs/head_depth"].dtype == np.uint16
        depth = g["obs/head_depth"][-1]
        assert 400 <= depth.min() and depth.max() <= 3100  # the simulated room: boxes, wall, floor in mm
        assert g["obs/head_image"][-1].std() > 10  # a rendered scene, not a blank frame
        # the base turned during the episode: so did the view
        assert np.abs(g["obs/head_image"][0].astype(int) - g["obs/head_image"][-1].astype(int)).mean() > 5
        assert g["obs/left_eef_pos"].shape == (n, 3) and g["next_obs/left_eef_pos"].shape == (n, 3)
        np.testing.assert_allclose(g["next_obs/left_eef_pos"][:-1], g["obs/left_eef_pos"][1:])
        # row k pairs action k with the observation of the same tick
        k0 = int(g.attrs["trimmed_rows"])
        for k in (0, n // 2, n - 1):
            a = ep.actions[k0 + k]
            o = ep.observations[k0 + k]
            np.testing.assert_allclose(acts[k, 0:6], a.arms[0].delta)
            np.testing.assert_allclose(acts[k, 14:17], a.base)
            pos = o.arms[0].pose.position
            np.testing.assert_allclose(g["obs/left_eef_pos"][k], [pos.x, pos.y, pos.z])
        ts = g["timestamps"][()]
        assert np.all(np.diff(ts) > 0)
        masks = [m.decode() for m in f["mask/train"][()]] + [m.decode() for m in f["mask/valid"][()]]
        assert sorted(masks) == ["demo_0"]
    # images never from the future: every row's frame was captured at or before its tick
    frames = ep.cameras[CAMS[0]].stamps
    pick = np.searchsorted(frames, ts, side="right") - 1
    assert np.all(pick >= 0) and np.all(frames[pick] <= ts)


def test_include_failure_and_hz(recording, tmp_path):
    import h5py

    d, _ = recording
    out = tmp_path / "all.hdf5"
    p = _export(d, "--format", "robomimic", "--out", str(out), "--include", "failure", "--hz", "20",
                "--no-images", "--valid-fraction", "0.5")
    assert p.returncode == 0, p.stderr[-3000:]
    with h5py.File(out, "r") as f:
        assert sorted(f["data"].keys()) == ["demo_0", "demo_1"]
        for name in ("demo_0", "demo_1"):
            ts = f[f"data/{name}/timestamps"][()]
            assert 15 < 1.0 / np.median(np.diff(ts)) < 25
            assert "obs/head_image" not in f[f"data/{name}"]
        assert len(f["mask/valid"]) == 1 and len(f["mask/train"]) == 1
    # rows at 20 Hz accumulate the ticks in between: total motion is preserved
    full = tmp_path / "full.hdf5"
    assert _export(d, "--format", "robomimic", "--out", str(full), "--no-images").returncode == 0
    with h5py.File(out, "r") as a, h5py.File(full, "r") as b:
        np.testing.assert_allclose(a["data/demo_0/actions"][:, 0:3].sum(0), b["data/demo_0/actions"][:, 0:3].sum(0),
                                   atol=2e-3)


def test_lerobot_export_layout(recording, tmp_path):
    import pyarrow.parquet as pq

    d, _ = recording
    out = tmp_path / "lr"
    p = _export(d, "--format", "lerobot", "--out", str(out), "--hz", "30", "--image-size", "64x48")
    assert p.returncode == 0, p.stderr[-3000:]
    from lerobot_schema import check_lerobot_v3

    info = check_lerobot_v3(str(out))
    assert info["total_episodes"] == 1 and info["fps"] == 30 and info["robot_type"] == "tiago"
    data = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    assert len(data["action"][0]) == 17
    assert data["frame_index"][:3] == [0, 1, 2]
    # the existing directory is refused, nothing changes
    p2 = _export(d, "--format", "lerobot", "--out", str(out))
    assert p2.returncode == 1 and "exists" in p2.stderr


def test_replay_into_fresh_simulator_follows_the_path(recording, procs, tmp_path):
    d, _ = recording
    start_sim(procs)
    p = subprocess.run([TELEMOMA, "replay", os.path.join(d, "episode_0001.bag"), "--robot", "tiago", "--yes",
                        "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    rep = json.loads(p.stdout[p.stdout.index("{"):])
    for side in ("left", "right"):
        e = rep["path_error"][side]
        assert e["p95_mm"] <= 5.0 and e["final_mm"] <= 5.0, rep
    # the simulator now stands where the episode ended: refused unless re-anchored with --from-current
    p = subprocess.run([TELEMOMA, "replay", os.path.join(d, "episode_0001.bag"), "--robot", "tiago", "--yes"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and "from the episode's start pose" in p.stderr and "--from-current" in p.stderr
    p = subprocess.run([TELEMOMA, "replay", os.path.join(d, "episode_0001.bag"), "--robot", "tiago", "--yes",
                        "--from-current"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "EE path error" in p.stdout
    # another robot's episode is refused with the file named
    p = subprocess.run([TELEMOMA, "replay", os.path.join(d, "episode_0001.bag"), "--robot", "hsr", "--yes"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "episode_0001.bag" in p.stderr and "tiago" in p.stderr
