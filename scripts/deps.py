"""Print pyproject.toml's runtime requirements (base + the named extras), one per line, for pip -r.

Used by scripts/setup.sh so that pyproject.toml is the one list of runtime dependencies. Requirements
whose project is pinned in requirements-nodeps.txt are left out: setup installs those with --no-deps.
Usage: python scripts/deps.py [EXTRA ...]   (Python >= 3.11: tomllib)
"""

import os
import re
import sys
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def name_of(req: str) -> str:
    return re.split(r"[\s;<>=!~\[]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def main(extras: list) -> int:
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        project = tomllib.load(f)["project"]
    optional = project.get("optional-dependencies", {})
    unknown = [e for e in extras if e not in optional]
    if unknown:
        print(f"unknown extra(s) {unknown}; pyproject.toml has {sorted(optional)}", file=sys.stderr)
        return 2
    nodeps = set()
    with open(os.path.join(ROOT, "requirements-nodeps.txt")) as f:
        nodeps = {name_of(line) for line in f if line.strip() and not line.startswith("#")}
    for req in project["dependencies"] + [r for e in extras for r in optional[e]]:
        if name_of(req) not in nodeps:
            print(req)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
