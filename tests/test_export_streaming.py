"""`telemoma export` streams: an episode's images are decoded and written chunk by chunk (bounded
memory, each bag streamed once), and the progress is a bar on a terminal, plain lines otherwise."""

import io
import os
import pty
import subprocess
import threading
import tracemalloc

import numpy as np
import pytest

from conftest import VENV_BIN
from record_dry import record_dry

TELEMOMA = os.path.join(VENV_BIN, "telemoma")
W, H = 320, 240
TICKS = 300


def _add_camera_frames(bag_path: str) -> int:
    """Append the tiago head camera (colour JPEG + 16UC1 PNG depth) to a recorded episode: one new
    frame 1 ms before every tick, so every row shows another frame (the most image data per row)."""
    import cv2
    import rosbag
    import rospy
    from sensor_msgs.msg import CompressedImage

    from telemoma.record.bagread import read_episode
    from telemoma.robots import load_profile
    from telemoma.sim.rgbd import DEPTH_HEADER

    cam = load_profile("tiago").cameras[0]
    stamps = read_episode(bag_path).stamps
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
    with rosbag.Bag(bag_path, "a") as bag:
        for k, t in enumerate(stamps):
            rgb = np.roll(base, k, axis=1)
            rgb[:8, :8] = k % 256  # the frame's number, readable after JPEG (a flat 8x8 block)
            ok, jpg = cv2.imencode(".jpg", rgb, [cv2.IMWRITE_JPEG_QUALITY, 95])
            depth = np.full((H, W), 500 + k, np.uint16)
            ok2, png = cv2.imencode(".png", depth)
            assert ok and ok2
            stamp = rospy.Time.from_sec(float(t) - 0.001)
            c = CompressedImage(format="rgb8; jpeg compressed bgr8", data=jpg.tobytes())
            d = CompressedImage(format="16UC1; compressedDepth png", data=DEPTH_HEADER + png.tobytes())
            c.header.stamp = d.header.stamp = stamp
            bag.write(cam.color, c, stamp)
            bag.write(cam.depth, d, stamp)
    return len(stamps)


@pytest.fixture(scope="module")
def camera_episode(tmp_path_factory):
    d = tmp_path_factory.mktemp("cams")
    record_dry(str(d), ["success"], ticks=TICKS)
    n = _add_camera_frames(str(d / "episode_0001.bag"))
    return d, n


def _run_export(argv):
    import argparse

    from telemoma.record.export import cli

    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return cli.run(p.parse_args(argv))


def test_robomimic_export_holds_one_chunk_of_images_not_the_episode(camera_episode, tmp_path, monkeypatch):
    """Peak Python/numpy memory while exporting native-size images stays far below the episode's
    decoded images (tracemalloc sees numpy's and OpenCV's arrays); the rows arrive in order and
    each bag is streamed once."""
    import h5py

    from telemoma.record.bagread import read_episode
    from telemoma.record.export import images
    from telemoma.record.framestream import BagFrames

    d, n = camera_episode
    monkeypatch.setattr(images, "CHUNK_BYTES", 2 * 1024 * 1024)
    passes = []
    orig_close = BagFrames.close

    def close(self):  # count how often each column streamed its bag
        if self._reader is not None:
            passes.append((self.topic, self.passes))
        orig_close(self)

    monkeypatch.setattr(BagFrames, "close", close)
    out = tmp_path / "native.hdf5"
    decoded = n * W * H * (3 + 2)  # colour uint8 x3 + depth uint16
    tracemalloc.start()
    try:
        rc = _run_export([str(d), "--format", "robomimic", "--out", str(out), "--image-size", "native"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert rc == 0
    assert decoded > 100e6 and peak < decoded / 4, f"peak {peak / 1e6:.1f} MB for {decoded / 1e6:.1f} MB of images"
    # per camera: one peek at its first frame (the column's shape), then one pass in row order
    assert {t: max(k for tt, k in passes if tt == t) for t, _ in passes} == {
        "/xtion/depth/image_raw/compressedDepth": 2, "/xtion/rgb/image_raw/compressed": 2}
    with h5py.File(out, "r") as f:
        g = f["data/demo_0"]
        rows = int(g.attrs["num_samples"])
        img, nxt = g["obs/head_image"], g["next_obs/head_image"]
        assert img.shape == (rows, H, W, 3) and img.chunks == (1, H, W, 3) and img.compression == "gzip"
        depth = g["obs/head_depth"][()]
        assert depth.shape == (rows, H, W, 1) and depth.dtype == np.uint16
        ts = g["timestamps"][()]
        # frame j (depth 500 + j, exact in PNG) was taken 1 ms before tick j; row k shows the newest frame
        # taken at or before its tick: frame k, or a later one when ticks came < 1 ms apart
        frame_t = read_episode(str(d / "episode_0001.bag")).stamps - 0.001
        pick = np.searchsorted(frame_t, ts + 1e-7, side="right") - 1
        assert np.all(pick >= 0) and np.mean(pick == int(g.attrs["trimmed_rows"]) + np.arange(rows)) > 0.9
        np.testing.assert_array_equal(depth[:, 0, 0, 0], 500 + pick)
        marks = img[:, 2:6, 2:6, :].reshape(rows, -1).mean(axis=1)  # the JPEG'd frame number (a flat block)
        assert np.all(np.abs(marks - pick % 256) < 2.5)
        np.testing.assert_array_equal(g["next_obs/head_depth"][:-1], depth[1:])  # chunk seams included
        np.testing.assert_array_equal(g["next_obs/head_depth"][-1], depth[-1])
        np.testing.assert_array_equal(nxt[rows - 1], img[rows - 1])


def test_image_column_chunks_are_bounded_and_in_order(camera_episode):
    from telemoma.record.bagread import read_episode
    from telemoma.record.export.rows import Options, build_rows
    from telemoma.robots import load_profile

    d, n = camera_episode
    profile = load_profile("tiago")
    cams = list(profile.cameras)
    ep = read_episode(str(d / "episode_0001.bag"), [t for c in cams for t in c.topics()])
    rows = build_rows(ep, profile.arms, cams, Options(image_size=(64, 48)))
    col = rows.obs["head_depth"]
    assert col.shape == (len(rows.actions), 48, 64, 1)  # known before anything is decoded but frame 0
    seen = []
    for a, arr in col.chunks(32):
        assert len(arr) <= 32 and a == len(seen)
        seen.extend(arr[:, 0, 0, 0].tolist())
    assert seen == [500 + int(p) for p in col.pick] and len(seen) == len(rows.actions)  # all rows, in order
    col.close()


def test_progress_bar_on_a_terminal_plain_lines_otherwise():
    from telemoma.record.export.progress import Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    p = Progress(2, term)
    p.start(1, "episode_0001.bag", 100, 200)
    for _ in range(20):
        p.advance(10)
    p.finish()
    text = term.getvalue()
    assert text.count("\r") >= 2 and "[1/2] episode_0001.bag |" in text and "100/100 frames 100%" in text
    assert text.endswith(" s\n") and text.count("\n") == 1  # one line per episode, redrawn in place
    plain = io.StringIO()
    p = Progress(2, plain)
    p.start(2, "episode_0002.bag", 50)
    p.advance(50)
    p.finish()
    lines = plain.getvalue().splitlines()
    assert "\r" not in plain.getvalue() and len(lines) == 2
    assert lines[0] == "export: episode 2/2 episode_0002.bag: 50 rows ..."
    assert lines[1].startswith("export: episode 2/2 episode_0002.bag: 50 rows written")


def test_export_cli_draws_a_bar_only_on_a_terminal(camera_episode, tmp_path):
    d, _ = camera_episode
    args = [TELEMOMA, "export", str(d), "--format", "lerobot", "--image-size", "64x48"]
    p = subprocess.run(args + ["--out", str(tmp_path / "plain")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "\r" not in p.stderr and "export: episode 1/1 episode_0001.bag" in p.stderr
    master, slave = pty.openpty()
    chunks = []
    reader = threading.Thread(target=lambda: _drain(master, chunks), daemon=True)
    reader.start()
    q = subprocess.run(args + ["--out", str(tmp_path / "tty")], stdout=subprocess.PIPE, stderr=slave, text=True,
                       timeout=300)
    os.close(slave)
    reader.join(10)
    os.close(master)
    err = b"".join(chunks).decode("utf-8", "replace")
    assert q.returncode == 0, err[-2000:]
    assert "\r[1/1] episode_0001.bag |" in err and "frames" in err and "export: episode" not in err
    assert os.path.isfile(tmp_path / "tty" / "meta" / "info.json")


def _drain(fd, out):
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:  # the pty closed
            return
        if not data:
            return
        out.append(data)


def test_a_terminated_export_leaves_no_temporary_file(camera_episode, tmp_path):
    import signal

    from conftest import wait_for

    d, _ = camera_episode
    out = tmp_path / "out"
    out.mkdir()
    p = subprocess.Popen([TELEMOMA, "export", str(d), "--format", "robomimic", "--out", str(out / "x.hdf5"),
                          "--image-size", "native"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: any(f.startswith(".export-") for f in os.listdir(out)) or p.poll() is not None, 120,
                 interval=0.02, what="the export to start writing")
        # frozen at once, mid-write (a sleep here let a fast machine finish the export first)
        os.kill(p.pid, signal.SIGSTOP)
        assert p.poll() is None, "the export finished before it could be terminated"
        assert any(f.startswith(".export-") for f in os.listdir(out)), "stopped after the temporary file went"
        p.terminate()  # delivered when it runs again
        os.kill(p.pid, signal.SIGCONT)
        p.wait(60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode != 0 and os.listdir(out) == []


def _long_rows(camera_episode, n):
    """The recorded episode's real rows (low-dimensional only), tiled to `n` rows: an hour-long
    episode's columns without recording one."""
    from telemoma.record.bagread import read_episode
    from telemoma.record.export.rows import Options, Rows, build_rows
    from telemoma.robots import load_profile

    d, _ = camera_episode
    ep = read_episode(str(d / "episode_0001.bag"))
    r = build_rows(ep, load_profile("tiago").arms, [], Options(cameras=False))
    reps = -(-n // len(r.actions))
    tile = lambda a: np.ascontiguousarray(np.tile(a, (reps,) + (1,) * (a.ndim - 1))[:n])  # noqa: E731
    return ep, Rows(tile(r.actions), r.layout, {k: tile(v) for k, v in r.obs.items()}, tile(r.stamps),
                    tile(r.ticks), 0, r.obs_info)


def _lerobot_peak(out, episodes, rows):
    from telemoma.record.export.lerobot import write_lerobot

    tracemalloc.start()
    try:
        write_lerobot(str(out), episodes, rows, 100, "tiago", {})
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_lerobot_frame_table_is_written_in_row_groups_not_collected(camera_episode, tmp_path):
    """The low-dimensional columns go to the data parquet one row group at a time: the peak memory of
    an export does not grow with the episodes exported, stays near one episode's own arrays (the
    per-episode statistics need those), and the file reads back equal, schema and values, to the one
    table a whole-dataset write gave."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from lerobot_schema import check_lerobot_v3
    from telemoma.record.export.lerobot import ROW_GROUP

    n = 12 * ROW_GROUP + 123
    ep, r = _long_rows(camera_episode, n)
    own = r.actions.nbytes + sum(v.nbytes for v in r.obs.values())
    one = _lerobot_peak(tmp_path / "one", [ep], [r])
    four = _lerobot_peak(tmp_path / "four", [ep] * 4, [r] * 4)
    # collected as Python lists (the former writer) the peak was ~7x one episode's arrays, and 4x that for 4
    assert one < 3 * own and four < 1.3 * one, (one / 1e6, four / 1e6, own / 1e6)
    info = check_lerobot_v3(str(tmp_path / "four"))
    assert info["total_frames"] == 4 * n
    f = pq.ParquetFile(tmp_path / "four" / "data" / "chunk-000" / "file-000.parquet")
    assert f.metadata.num_row_groups == 4 * -(-n // ROW_GROUP)
    assert max(f.metadata.row_group(i).num_rows for i in range(f.metadata.num_row_groups)) == ROW_GROUP
    state = np.concatenate([r.obs[k] for k in r.obs], axis=1).astype(np.float32)
    na, ns = r.actions.shape[1], state.shape[1]
    want = pa.table({
        "action": pa.array(np.tile(r.actions.astype(np.float32), (4, 1)).tolist(), pa.list_(pa.float32(), na)),
        "observation.state": pa.array(np.tile(state, (4, 1)).tolist(), pa.list_(pa.float32(), ns)),
        "timestamp": pa.array(np.tile((np.arange(n) / 100).astype(np.float32), 4), pa.float32()),
        "frame_index": pa.array(np.tile(np.arange(n), 4), pa.int64()),
        "episode_index": pa.array(np.repeat(np.arange(4), n), pa.int64()),
        "index": pa.array(np.arange(4 * n), pa.int64()),
        "task_index": pa.array(np.zeros(4 * n, np.int64), pa.int64()),
    })
    got = f.read()
    assert got.schema.remove_metadata() == want.schema and got.equals(want)
