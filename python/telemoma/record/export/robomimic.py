"""The robomimic HDF5 layout (robomimic/utils/dataset.py reads it; docs/datasets/overview.md):

    data            attrs total (samples), env_args (JSON: env_name, type, env_kwargs + robot, config,
                    action layout, observation keys)
    data/demo_<i>   attrs num_samples (+ episode, source bag, outcome, flags); datasets actions (N, D),
                    rewards (N,), dones (N,), states (N, 0: no simulator state), obs/<key>, next_obs/<key>
    mask/train, mask/valid   demo names (bytes)

Written to a temporary file next to FILE and renamed at the end: a failed export leaves nothing.
"""

import json
import os
import tempfile
from typing import Any, Dict, List, Sequence

import numpy as np

from .rows import Rows

GYM_TYPE = 2  # robomimic EnvType: an environment robomimic does not build itself


def split_valid(names: Sequence[str], fraction: float, seed: int = 0) -> List[str]:
    if not 0.0 <= fraction < 1.0:
        raise ValueError(f"--valid-fraction must be in [0, 1), got {fraction}")
    k = int(round(fraction * len(names)))
    if fraction > 0 and k == 0 and len(names) > 1:
        k = 1
    rng = np.random.default_rng(seed)
    return sorted(rng.choice(list(names), size=k, replace=False).tolist()) if k else []


def write_robomimic(out: str, episodes: Sequence[Any], rows: Sequence[Rows], env_kwargs: Dict[str, Any],
                    valid_fraction: float = 0.1) -> Dict[str, Any]:
    import h5py

    out = os.path.abspath(out)
    d = os.path.dirname(out)
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".export-", suffix=".hdf5", dir=d)
    os.close(fd)
    try:
        names = []
        total = 0
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            for i, (ep, r) in enumerate(zip(episodes, rows)):
                name = f"demo_{i}"
                names.append(name)
                g = data.create_group(name)
                n = len(r.actions)
                g.attrs["num_samples"] = n
                g.attrs["episode"] = int(ep.meta.get("index", i))
                g.attrs["source_bag"] = os.path.basename(ep.path)
                g.attrs["outcome"] = ep.outcome
                g.attrs["flags"] = json.dumps(ep.meta.get("flags") or [])
                g.attrs["trimmed_rows"] = r.trimmed
                g.create_dataset("actions", data=r.actions)
                rewards = np.zeros(n)
                if ep.outcome == "success":
                    rewards[-1] = 1.0
                dones = np.zeros(n, dtype=np.int64)
                dones[-1] = 1
                g.create_dataset("rewards", data=rewards)
                g.create_dataset("dones", data=dones)
                g.create_dataset("states", data=np.zeros((n, 0)))
                g.create_dataset("timestamps", data=r.stamps)
                for grp, shift in (("obs", 0), ("next_obs", 1)):
                    og = g.create_group(grp)
                    for key, v in r.obs.items():
                        arr = v if shift == 0 else np.concatenate([v[1:], v[-1:]], axis=0)
                        kw: Dict[str, Any] = {}
                        if arr.ndim == 4:
                            kw = {"chunks": (1,) + arr.shape[1:], "compression": "gzip", "compression_opts": 4}
                        og.create_dataset(key, data=arr, **kw)
                total += n
            data.attrs["total"] = total
            env_args = {"env_name": f"TeleMoMa-{env_kwargs.get('robot', '')}", "type": GYM_TYPE,
                        "env_kwargs": env_kwargs}
            env_args.update({k: env_kwargs[k] for k in ("robot", "config", "action_layout") if k in env_kwargs})
            data.attrs["env_args"] = json.dumps(env_args)
            valid = split_valid(names, valid_fraction)
            train = [n for n in names if n not in valid]
            f.create_dataset("mask/train", data=np.array(train, dtype="S"))
            f.create_dataset("mask/valid", data=np.array(valid, dtype="S"))
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return {"file": out, "demos": len(names), "samples": total}
