"""Real network faults between two network namespaces joined by a veth pair (root only): the robot
side (`telemoma sim`, `telemoma remote serve`) in this namespace, the operator in the other one.
netem delay 0/50/150 ms and 1 %/5 % loss where `tc netem` works; then the cable is pulled."""

import json
import os
import subprocess
import time

import pytest

from conftest import VENV_BIN, Processes, wait_for
from remote_rig import Odometry, RobotSide, start_sim
from telemoma.remote import netns

NO_NETNS = netns.available()
NO_NETEM = netns.netem_available()
BASE_ONLY = """
devices:
  script:
    type: scripted
    parts: [base]
    params: {rate_hz: 50, base_twist: [0.1, 0.0, 0.0]}
"""


@pytest.fixture
def veth(ros_node, tmp_path):
    if NO_NETNS:
        pytest.skip(f"network namespaces unavailable here: {NO_NETNS} (the loopback tests still run)")
    procs = Processes()
    pair = netns.NetnsPair()
    pair.create()
    try:
        start_sim(procs)
        side = RobotSide(procs, str(tmp_path), host=netns.SERVER_ADDR)
        odom = Odometry()
        yield pair, side, odom, procs, str(tmp_path)
        odom.close()
    finally:
        procs.stop_all()
        pair.destroy()


@pytest.mark.skipif(bool(NO_NETEM), reason=f"tc netem unavailable here: {NO_NETEM}")
def test_delay_and_loss(veth):
    pair, side, odom, procs, tmp = veth
    rows = []
    for delay, loss in ((0, 0), (50, 0), (150, 0), (0, 1), (0, 5)):
        pair.netem(delay_ms=delay, loss_pct=loss)
        cmd = pair.exec_prefix() + [os.path.join(VENV_BIN, "telemoma"), "bench", "remote", "--json", "--seconds", "4",
                                    "--client-only", side.url, "--token-file", side.token_path,
                                    "--known-hosts", os.path.join(tmp, "known_bench"), "--base", "0.1"]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        m = json.loads(r.stdout.strip().splitlines()[-1])
        rows.append((delay, loss, m))
        print(f"netem delay {delay} ms each way, loss {loss} %: action RTT p50 {m['action_rtt_ms']['p50']} ms "
              f"p99 {m['action_rtt_ms']['p99']} ms, frames {m['frames_per_s']}/s, frame latency p50 "
              f"{m['frame_latency_ms']['p50']} ms")
        assert m["actions_acked_per_s"] > 20
    base_rtt = rows[0][2]["action_rtt_ms"]["p50"]
    for delay, _loss, m in rows:
        if delay:
            print(f"added action latency at {delay} ms: {m['action_rtt_ms']['p50'] - base_rtt:.1f} ms round trip")
            assert m["action_rtt_ms"]["p50"] >= 2 * delay * 0.9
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
