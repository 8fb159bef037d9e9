"""The per-tick IK allocates nothing (issue 9): a malloc-counting shim (LD_PRELOAD) around a subprocess
that runs tracking-IK ticks -- with and without self-collision constraints -- inside C++ with the GIL
released (none allowed), and through the Python binding with a reused result (`out=`: only pybind11's
own two argument vectors per call)."""

import os
import shutil
import subprocess
import sys
import textwrap

import pytest

SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>
static long count = 0;
static void* (*real_malloc)(size_t) = 0;
static void* (*real_calloc)(size_t, size_t) = 0;
static void* (*real_realloc)(void*, size_t) = 0;
static int (*real_memalign)(void**, size_t, size_t) = 0;
static char boot[4096]; static size_t boot_used = 0;
long kin_malloc_count(void) { return count; }
void* malloc(size_t n) { if (!real_malloc) real_malloc = dlsym(RTLD_NEXT, "malloc"); ++count; return real_malloc(n); }
void* calloc(size_t a, size_t b) {
  if (!real_calloc) {  /* dlsym itself may calloc: serve it from a static buffer */
    size_t n = a * b; if (boot_used + n > sizeof boot) return 0;
    void* p = boot + boot_used; boot_used += (n + 15) & ~(size_t)15; return p;
  }
  ++count; return real_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  if (!real_realloc) real_realloc = dlsym(RTLD_NEXT, "realloc"); ++count; return real_realloc(p, n);
}
int posix_memalign(void** p, size_t a, size_t n) {
  if (!real_memalign) real_memalign = dlsym(RTLD_NEXT, "posix_memalign"); ++count; return real_memalign(p, a, n);
}
__attribute__((constructor)) static void init(void) { real_calloc = dlsym(RTLD_NEXT, "calloc"); }
"""

CHILD = textwrap.dedent("""
    import ctypes, json, numpy as np
    from telemoma import kinematics as kin
    from telemoma._kinematics import _tracking_steps
    from telemoma.kinematics.collision import collision_for
    count = ctypes.CDLL(None).kin_malloc_count
    count.restype = ctypes.c_long
    out = {}
    for label, robot, name, coll in (("tiago_left", "tiago", "left", False),
                                     ("tiago_left_collision", "tiago", "left", True),
                                     ("tiago_left_collision_in_margin", "tiago", "left", "in_margin"),
                                     ("fetch_arm_collision", "fetch", "arm", True),
                                     ("hsr_whole_body_collision", "hsr", "whole_body", True)):
        chain = kin.chain_for(robot, name)
        sc = collision_for(robot, chain) if coll else None
        ik = kin.TrackingIK(chain, weights=kin.default_weights(chain), collision=sc)
        q = np.array(chain.nominal)
        if coll == "in_margin":  # a seed inside the margin: constraints, warm start and releases every tick
            q = next(c for c in chain.random_configurations(2000, 5) if sc.distance(c)[0] < 0.5 * sc.margin)
        pos, quat = chain.fk(q)
        pos = np.asarray(pos) + 0.05  # far enough that every tick works (limits, scaling)
        res = kin.TrackingResult()
        _tracking_steps(ik, q, pos, quat, 0.01, 2, res)  # warm-up: sizes the result once
        # the call itself (argument conversion, GIL release) costs a few, independent of the tick count
        b0 = count(); _tracking_steps(ik, q, pos, quat, 0.01, 0, res); b1 = count()
        c0 = count(); _tracking_steps(ik, q, pos, quat, 0.01, 1000, res); c1 = count()
        ik.step(q, pos, quat, 0.01, out=res)
        c2 = count()
        for _ in range(1000):
            ik.step(q, pos, quat, 0.01, out=res)
        c3 = count()
        out[label] = {"cpp_ticks": (c1 - c0) - (b1 - b0), "binding_ticks": c3 - c2}
    print(json.dumps(out))
""")


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler for the malloc-counting shim")
def test_tracking_ticks_do_not_allocate(tmp_path):
    src = tmp_path / "shim.c"
    src.write_text(SHIM)
    lib = tmp_path / "shim.so"
    subprocess.run(["cc", "-O1", "-shared", "-fPIC", "-o", str(lib), str(src), "-ldl"], check=True, timeout=120)
    env = dict(os.environ, LD_PRELOAD=str(lib))
    r = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    import json

    counts = json.loads(r.stdout.strip().splitlines()[-1])
    for label, c in counts.items():
        assert c["cpp_ticks"] == 0, f"{label}: {c['cpp_ticks']} heap allocations in 1000 C++ ticks"
        # through the binding (numpy float64 inputs, a reused result): only pybind11's dispatcher, which
        # puts the call's arguments into two std::vectors (main's binding made 17 per call)
        assert c["binding_ticks"] <= 2050, f"{label}: {c['binding_ticks']} heap allocations in 1000 binding calls"
