"""The robomimic HDF5 layout (robomimic/utils/dataset.py reads it; docs/datasets/overview.md):

    data            attrs total (samples), env_args (JSON: env_name, type, env_kwargs + robot, config,
                    action layout, observation keys)
    data/demo_<i>   attrs num_samples (+ episode, source bag, outcome, flags); datasets actions (N, D),
                    rewards (N,), dones (N,), states (N, 0: no simulator state), obs/<key>, next_obs/<key>
    mask/train, mask/valid   demo names (bytes)

Images are written chunk by chunk as they are decoded (an episode's images are never all in memory).
Written to a temporary file next to FILE and renamed at the end: a failed export leaves nothing.
"""

import json
import os
import tempfile
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import cancel
from .images import ImageColumn
from .progress import Progress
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


def _write_images(og: Any, ng: Any, key: str, col: ImageColumn, progress: Optional[Progress]) -> None:
    """obs/<key> and next_obs/<key> (the next row's image; the last row repeats), written chunk by
    chunk as the column decodes them: HDF5 chunks of one image, gzip."""
    n = len(col)
    kw: Dict[str, Any] = {"shape": col.shape, "dtype": col.dtype, "chunks": (1,) + col.shape[1:],
                          "compression": "gzip", "compression_opts": 4}
    obs, nxt = og.create_dataset(key, **kw), ng.create_dataset(key, **kw)
    for a, arr in col.chunks():
        b = a + len(arr)
        obs[a:b] = arr
        if a == 0:
            if b > 1:
                nxt[0:b - 1] = arr[1:]
        else:
            nxt[a - 1:b - 1] = arr
        if b == n:
            nxt[n - 1] = arr[-1]
        if progress is not None:
            progress.advance(len(arr))
    col.close()


def write_robomimic(out: str, episodes: Sequence[Any], rows: Sequence[Rows], env_kwargs: Dict[str, Any],
                    valid_fraction: float = 0.1, progress: Optional[Progress] = None) -> Dict[str, Any]:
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
                og, ng = g.create_group("obs"), g.create_group("next_obs")
                images = [k for k, v in r.obs.items() if isinstance(v, ImageColumn)]
                if progress is not None:
                    progress.start(i + 1, os.path.basename(ep.path), n, n * len(images))
                for key, v in r.obs.items():
                    if key in images:
                        _write_images(og, ng, key, v, progress)
                    else:
                        og.create_dataset(key, data=v)
                        ng.create_dataset(key, data=np.concatenate([v[1:], v[-1:]], axis=0))
                total += n
                if progress is not None:
                    progress.finish()
            data.attrs["total"] = total
            env_args = {"env_name": f"TeleMoMa-{env_kwargs.get('robot', '')}", "type": GYM_TYPE,
                        "env_kwargs": env_kwargs}
            env_args.update({k: env_kwargs[k] for k in ("robot", "config", "action_layout") if k in env_kwargs})
            data.attrs["env_args"] = json.dumps(env_args)
            valid = split_valid(names, valid_fraction)
            train = [n for n in names if n not in valid]
            f.create_dataset("mask/train", data=np.array(train, dtype="S"))
            f.create_dataset("mask/valid", data=np.array(valid, dtype="S"))
        cancel.check()  # a SIGTERM whose exception a finaliser swallowed
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return {"file": out, "demos": len(names), "samples": total}
