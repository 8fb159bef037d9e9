"""Hostile configuration files get the usual clear `file:line: ...` error, fast, with little memory:
a 'billion laughs' file, a self-referencing alias, deep nesting, non-UTF-8 bytes."""

import os
import subprocess
import sys
import time
import tracemalloc

import pytest

from telemoma.config import ConfigError, load_yaml

LAUGHS = "\n".join(["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
                   + [f"{c}: &{c} [{', '.join(['*' + p] * 9)}]" for p, c in zip("abcdefgh", "bcdefghi")]) + "\n"


def test_billion_laughs_is_refused_fast_and_small(tmp_path):
    assert len(LAUGHS.encode()) < 600  # the 500-byte file expanded to 9^9 values
    path = tmp_path / "laughs.yaml"
    path.write_text(LAUGHS)
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=r"laughs.yaml: expands to more than 100000 values"):
        load_yaml(str(path))
    took = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert took < 5.0 and peak < 20e6, (took, peak)  # was > 120 s and 1.2 GB (loose bounds: slow CI)


def test_teleop_check_refuses_the_billion_laughs_config(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(LAUGHS)
    p = subprocess.run([os.path.join(os.path.dirname(sys.executable), "telemoma"), "teleop", "--robot", "tiago",
                        "--config", str(path), "--check"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "expands to more than" in p.stdout + p.stderr
    assert "Traceback" not in p.stdout + p.stderr


def test_aliases_are_shared_and_still_work(tmp_path):
    y = load_yaml("x.yaml", "base: &p {gain: 2.0, port: 8443}\nleft: *p\nright: *p\nlist: [*p, *p]\n")
    assert y.data["left"] == {"gain": 2.0, "port": 8443} and y.data["left"] is y.data["right"]
    assert y.where("right") == "x.yaml:3" and y.where("left", "gain") == "x.yaml:2"


@pytest.mark.parametrize("text, why", [
    ("a: &x\n  b: *x\n", r"x.yaml:1: an alias refers to the node that contains it"),
    ("a: &x [1, *x]\n", r"x.yaml:1: an alias refers to the node that contains it"),
    ("[" * 3000 + "]" * 3000, r"x.yaml: nested too deeply"),
    ("a:\n" + "".join("  " * i + f"b{i}:\n" for i in range(1, 80)), r"x.yaml:\d+: nested deeper than 64 levels"),
    ("a: !!python/object:os.system ls\n", r"x.yaml:1: could not determine a constructor"),
])
def test_recursive_deep_and_code_tags_are_clear_errors(text, why):
    with pytest.raises(ConfigError, match=why):
        load_yaml("x.yaml", text)


def test_non_utf8_file_names_the_file_and_line(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"description: ok\nname: caf\xe9\n")
    with pytest.raises(ConfigError, match=r"latin1.yaml:2: not UTF-8 text \(byte 0xe9 at offset 25\)"):
        load_yaml(str(path))
