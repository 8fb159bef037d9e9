"""`telemoma bench record`: its JSON holds the figures issue 11 names, each one what was counted in the
run (no timing is asserted: the figures are the machine's), and bad arguments are refused."""

import json
import math
import os
import subprocess

from conftest import VENV_BIN

TELEMOMA = os.path.join(VENV_BIN, "telemoma")


def test_bench_record_json_counts_what_it_measured():
    r = subprocess.run([TELEMOMA, "bench", "record", "--json", "--duration", "2", "--pairs", "1"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(r.stdout)
    assert d["robot"] == "hsr" and d["camera_sched"] == "batch" and d["sim_sched"] == "batch"
    assert d["dropped_frames"] == 0 and not d["errors"]
    assert d["mb_per_s"] > 0 and d["cpu_percent"] > 0
    p99, p50 = d["loop_latency_p99_ms"], d["loop_latency_p50_ms"]
    for mode in ("off", "on"):
        assert 0 < p50[mode] <= p99[mode] and math.isfinite(p99[mode])
        # HSR: one arm command per tick carries its sample's stamp
        ticks = d["slowest_ticks"][mode]["ticks"]
        assert ticks > 10 and d["latency_samples"][mode] == ticks
        slow = d["slowest_ticks"][mode]["slowest_1pct_median_ms"]
        assert slow["wall"] >= slow["cpu"] > 0 and slow["run_queue"] >= 0
    assert len(d["loop_latency_p99_ms_per_phase"]) == 2 and len(d["loop_latency_p99_ratio_per_pair"]) == 1
    assert set(d["camera_rate_hz"]) == {"/hsrb/head_rgbd_sensor/rgb/image_rect_color/compressed",
                                        "/hsrb/head_rgbd_sensor/depth_registered/image_rect_raw/compressedDepth",
                                        "/hsrb/hand_camera/image_raw/compressed"}
    assert all(v > 0 for v in d["camera_rate_hz"].values())


def test_bench_record_refuses_bad_arguments_and_explains_its_modes():
    r = subprocess.run([TELEMOMA, "bench", "record", "--pairs", "0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--pairs >= 1" in r.stderr
    h = subprocess.run([TELEMOMA, "bench", "record", "--help"], capture_output=True, text=True, timeout=60)
    assert h.returncode == 0
    assert "What the latency is" in h.stdout and "--streams-in-off" in h.stdout and "--sim-sched" in h.stdout
