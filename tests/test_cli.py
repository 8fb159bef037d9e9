"""The command line: --help on every subcommand, the dry-run teleop and the channel benchmark."""

import json
import os
import subprocess
import sys

import pytest

from telemoma.cli import build_parser

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")


def run(*args, timeout=120):
    return subprocess.run([TELEMOMA, *args], capture_output=True, text=True, timeout=timeout)


def _subcommands():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    out = []
    for name, p in sub.choices.items():
        out.append((name,))
        if name == "bench":
            bsub = next(a for a in p._actions if a.dest == "bench")
            out += [("bench", b) for b in bsub.choices]
    return out


@pytest.mark.parametrize("cmd", _subcommands(), ids=lambda c: " ".join(c))
def test_every_subcommand_has_help(cmd):
    r = run(*cmd, "--help", timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: telemoma " + " ".join(cmd))


def test_no_command_prints_help_and_fails():
    r = run()
    assert r.returncode == 2 and "teleop" in r.stdout


def test_dry_run_teleop_runs_the_channel_end_to_end():
    r = run("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--duration", "1.2", timeout=60)
    assert r.returncode == 0, r.stderr
    assert "device script (scripted) drives" in r.stderr
    assert "tick 100 base=[0.1 0.  0.1]" in r.stderr  # the dry-run robot logs the consolidated commands
    assert "ran 12" in r.stderr


def test_teleop_bad_config_fails_clearly(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("devices:\n  x:\n    type: scripted\n    parts: [base]\n    params: {rate_hz: -5}\n")
    r = run("teleop", "--robot", "tiago", "--config", str(bad), "--dry-run", "--duration", "0.5", timeout=60)
    assert r.returncode == 1
    assert "scripted device: rate_hz must be in [1, 1000], got -5" in r.stderr


def test_bench_channel_json_shape():
    r = run("bench", "channel", "--json", "--duration", "1", timeout=60)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("tick_us", "period_jitter_ms"):
        assert d[key]["median"] > 0 and d[key]["p99"] >= d[key]["median"]
    assert 90 < d["rate_hz"] < 110 and d["ticks"] >= 95 and d["samples_accepted"] > 100
