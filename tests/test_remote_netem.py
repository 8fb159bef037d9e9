"""Real network faults between two network namespaces joined by a veth pair (root only): the robot
side (`telemoma sim`, `telemoma remote serve`) in this namespace, the operator in the other one.
Delay 0/50/150 ms and 1 %/5 % loss (tc netem where the kernel has sch_netem, else the userspace
impairment link of netns.py / impair.py); then the cable is pulled."""

import json
import os
import subprocess
import time

import pytest

from conftest import VENV_BIN, Processes, wait_for
from remote_rig import Odometry, RobotSide, start_sim
from telemoma.remote import netns

NO_NETNS = netns.available()
NO_IMPAIR = netns.impairment_available()
BASE_ONLY = """
devices:
  script:
    type: scripted
    parts: [base]
    params: {rate_hz: 50, base_twist: [0.1, 0.0, 0.0]}
"""


@pytest.fixture
def veth(ros_node, tmp_path):
    if NO_NETNS or NO_IMPAIR:
        pytest.skip(f"network namespaces unavailable here: {NO_NETNS or NO_IMPAIR} (the loopback tests still run)")
    procs = Processes()
    pair = netns.NetnsPair()
    pair.create()
    try:
        start_sim(procs)
        side = RobotSide(procs, str(tmp_path), host=pair.server_addr)
        odom = Odometry()
        yield pair, side, odom, procs, str(tmp_path)
        odom.close()
    finally:
        procs.stop_all()
        pair.destroy()


SCENARIOS = ((0, 0), (50, 0), (150, 0), (0, 1), (0, 5))  # (delay ms each way, loss %), the runs
SLACK_MS = 75.0  # what a busy machine may add to a round trip beyond the configured delay (loopback p50 ~1 ms)


def _bench_through(pair, side, tmp, seconds=4.0):
    cmd = pair.exec_prefix() + [os.path.join(VENV_BIN, "telemoma"), "bench", "remote", "--json", "--seconds",
                                str(seconds), "--client-only", side.url, "--token-file", side.token_path,
                                "--known-hosts", os.path.join(tmp, "known_bench"), "--base", "0.1"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_delay_and_loss(veth):
    """The issue's delay and loss runs, through tc netem where the kernel has it, else through the
    userspace impairment link; bounds come from the configured delay and loss, not from a measurement."""
    pair, side, odom, procs, tmp = veth
    print(f"impairment: {pair.describe()}")
    rows = []
    for delay, loss in SCENARIOS:
        pair.impair(delay_ms=delay, loss_pct=loss, seed=14)
        before = pair.stats()
        m = _bench_through(pair, side, tmp)
        after = pair.stats()
        seen, lost = after["received"] - before["received"], after["lost"] - before["lost"]
        rows.append((delay, loss, m))
        rtt, fl = m["action_rtt_ms"], m["frame_latency_ms"]
        print(f"delay {delay} ms each way, loss {loss} %: action RTT p50 {rtt['p50']} p99 {rtt['p99']} ms, "
              f"{m['actions_acked_per_s']} actions/s acked, {m['frames_per_s']} frames/s, frame latency p50 "
              f"{fl['p50']} p99 {fl['p99']} ms; link: {seen} packets, "
              f"{lost} lost ({100.0 * lost / max(seen, 1):.2f} %)")
        assert m["actions_acked_per_s"] > 20  # of 100/s sent
        assert m["frames_per_s"] >= 5  # of 15/s asked for: frames are dropped when the link is behind, not queued
        assert rtt["p50"] >= 2 * delay - 1.0  # a round trip crosses the delay twice (1 ms: clock granularity)
        assert rtt["p50"] <= 2 * delay + SLACK_MS
        if delay:
            assert fl["p50"] >= 0.8 * delay  # one way; the clock offset comes from the fastest ping
        assert after["overflow"] == before["overflow"] and after["send_errors"] == before["send_errors"]
        # the loss applied per packet: binomial, 6 standard deviations (+2 packets)
        p = loss / 100.0
        assert abs(lost - p * seen) <= 6 * (seen * p * (1 - p)) ** 0.5 + 2, (seen, lost)
        assert seen > 400 * 4  # packets crossed the link (>= one per action each way)
    base_rtt = rows[0][2]["action_rtt_ms"]["p50"]
    for delay, loss, m in rows[1:]:
        print(f"added action latency at {delay} ms / {loss} %: p50 {m['action_rtt_ms']['p50'] - base_rtt:+.1f} ms, "
              f"p99 {m['action_rtt_ms']['p99'] - rows[0][2]['action_rtt_ms']['p99']:+.1f} ms round trip")
    pair.restore()


def test_link_cut_stops_the_base_and_the_operator_reconnects(veth):
    pair, side, odom, procs, tmp = veth
    cfg = os.path.join(tmp, "base_only.yaml")
    with open(cfg, "w") as f:
        f.write(BASE_ONLY)
    log = open(os.path.join(tmp, "operator.log"), "w")
    procs.start(pair.exec_prefix() + [os.path.join(VENV_BIN, "telemoma"), "teleop", "--remote", side.url,
                                      "--config", cfg, "--token-file", side.token_path, "--console", "off"],
                env={"XDG_CONFIG_HOME": tmp}, stdout=log, stderr=subprocess.STDOUT)
    wait_for(lambda: odom.vx() > 0.05, 40, what="the base driven from the other namespace")
    time.sleep(1.0)
    t_cut = time.monotonic()
    pair.cut()
    wait_for(lambda: odom.stopped_since(t_cut) is not None and time.monotonic() - t_cut > 0.8, 5, what="the stop")
    stop_s = odom.stopped_since(t_cut)
    print(f"link cut -> base at rest at the simulator's odometry: {stop_s * 1e3:.0f} ms (goal <= 250 ms)")
    assert stop_s < 0.6  # the staleness timeout (0.15 s) + odometry and controller delays + CI slack
    time.sleep(3.5)  # both sides notice the dead link (server: unanswered pings; client: silence)
    assert abs(odom.vx()) < 1e-3
    t_back = time.monotonic()
    pair.reconnect()
    wait_for(lambda: odom.vx() > 0.05, 30, what="the base driven again after the reconnect")
    print(f"link back -> base driven again: {time.monotonic() - t_back:.2f} s (client backoff <= 2 s)")
    assert "no answer to pings" in side.text() and "link considered lost" in side.text()
