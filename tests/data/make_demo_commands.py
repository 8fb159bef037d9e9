"""Make the reference command bags of tests/test_regression_demo.py: the bundled demo session
(demo_session.bag, configs/demo_vr.yaml) replayed offline and deterministically through the VR
parser, the channel and each robot interface (`telemoma replay --offline`), one bag per robot:
tests/data/demo_commands_{tiago,hsr,fetch}.bag. Message time = the virtual send time.

Regenerate after a deliberate change of the command computation (IK, mapping, limits, channel),
review the diff of the summaries it prints, and commit the bags:
    .venv/bin/python tests/data/make_demo_commands.py            (all robots)
    .venv/bin/python tests/data/make_demo_commands.py tiago      (one)
"""

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SESSION = os.path.join(HERE, "demo_session.bag")
ROBOTS = ("tiago", "hsr", "fetch")

# glibc's libm runs FMA, AVX or SSE2 code for sin, cos, atan2, ... depending on the CPU, and those
# differ in the last bit; everything else on the command path is CPU-independent (frames.py). The
# references are made and checked with libm's SSE2 code on every machine (glibc >= 2.33 on x86-64),
# so a reference made on one machine holds on any other.
PINNED_ENV = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX,-AVX2,-FMA,-FMA4"}


def reference(robot: str) -> str:
    return os.path.join(HERE, f"demo_commands_{robot}.bag")


def environment(base: dict) -> dict:
    """`base` with the pinned libm code paths (the regression test runs the replay in it too)."""
    return dict(base, **PINNED_ENV)


def command(robot: str, out: str) -> list:
    """The command line that makes `out` (the regression test runs the same one)."""
    return [sys.executable, "-m", "telemoma.cli", "-q", "replay", SESSION, "--robot", robot, "--offline",
            "--commands-out", out]


def main(argv: list) -> int:
    robots = argv or list(ROBOTS)
    for robot in robots:
        if robot not in ROBOTS:
            print(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}", file=sys.stderr)
            return 2
        env = environment(dict(os.environ, PYTHONPATH=os.path.join(ROOT, "python")))
        subprocess.run(command(robot, reference(robot)), check=True, env=env, cwd=ROOT)
        print(f"wrote {reference(robot)} ({os.path.getsize(reference(robot)) / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
