#!/usr/bin/env bash
# Run CI (`.ci/run`: the README's `make test`, set-up included) on Debian 13 (trixie) from a Debian 12 (or any
# Debian) machine with no container engine: a debootstrap root in a folder, a fresh clone of this checkout's
# HEAD inside it, and a private mount namespace for /proc, /sys, /dev, /dev/pts and /dev/shm (nothing is left
# mounted on the host, whatever happens). See --help. Records go to docs/platforms.md by hand.
set -euo pipefail
say() { printf '\033[1m[deb13]\033[0m %s\n' "$*"; }
die() { printf '\033[1;31m[deb13] error:\033[0m %s\n' "$*" >&2; exit 2; }

usage() {
  cat <<'EOF'
usage: scripts/debian13-chroot.sh [OPTIONS] [-- PYTEST ARGS...]

Builds (once) a Debian 13 (trixie) root with debootstrap, clones this checkout's HEAD into it as a fresh
clone (with a read-only copy of ../shared beside it, as CI lays one), and runs there, as root with CI=true
and no standard input, exactly what CI runs: `bash .ci/run` (scripts/setup.sh installs the APT packages,
the venv and the extension; then `make test`). With PYTEST ARGS it runs scripts/setup.sh and then
scripts/test.sh PYTEST ARGS instead (e.g. -- tests/test_channel.py -x).

Options:
  --root DIR      the trixie root (default: $TELEMOMA_DEB13_ROOT or /var/tmp/telemoma-debian13). Built when
                  DIR/etc/debian_version is missing; reused (apt and pip caches warm) otherwise.
  --suite NAME    Debian suite for a new root (default: trixie)
  --mirror URL    Debian mirror (default: http://deb.debian.org/debian)
  --python MODE   where the CPython 3.11 / 3.8 that set-up looks for come from:
                    host  (default) this machine's pyenv builds (/root/.pyenv/versions/3.11.*, 3.8.*),
                          bind-mounted read-only at the same paths, as a CI image with pyenv has them
                    bare  none: a plain trixie (system Python 3.13 only); set-up then stops and says
                          how to provide a 3.11, and the Python 3.8 leg skips saying why
  --slow 0|1      TELEMOMA_SLOW for the run (default 1: include the catkin and `pip install .[vision]` tests)
  --py38 0|1      TELEMOMA_PY38 for the run (default 1: the Python 3.8 leg runs, or skips saying why)
  --ref REF       commit to clone (default: HEAD; uncommitted changes are NOT tested)
  --log FILE      full log of the run (default: /tmp/telemoma-deb13-<UTC time>.log)
  --shell         open an interactive shell in the prepared root instead of running CI
  -h, --help      this text

Needs root (debootstrap, chroot, mounts), about 4 GB in DIR, and the Debian mirror and PyPI reachable.
Exit status: that of the run (0 = every test passed), 2 for a usage or preparation error.
Example: nice scripts/debian13-chroot.sh --root /work/deb13-root --slow 0
EOF
}

ROOTDIR=${TELEMOMA_DEB13_ROOT:-/var/tmp/telemoma-debian13}
SUITE=trixie
MIRROR=http://deb.debian.org/debian
PYMODE=host
SLOW=1
PY38=1
REF=""
LOG=""
SHELL_ONLY=0
PYARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --root) ROOTDIR=${2:?--root needs a directory}; shift 2;;
    --suite) SUITE=${2:?--suite needs a name}; shift 2;;
    --mirror) MIRROR=${2:?--mirror needs a URL}; shift 2;;
    --python) PYMODE=${2:?--python needs host or bare}; shift 2;;
    --slow) SLOW=${2:?--slow needs 0 or 1}; shift 2;;
    --py38) PY38=${2:?--py38 needs 0 or 1}; shift 2;;
    --ref) REF=${2:?--ref needs a commit}; shift 2;;
    --log) LOG=${2:?--log needs a file}; shift 2;;
    --shell) SHELL_ONLY=1; shift;;
    -h|--help) usage; exit 0;;
    --) shift; PYARGS=("$@"); break;;
    *) usage >&2; die "unknown argument: $1";;
  esac
done
case "$PYMODE" in host|bare) ;; *) die "--python must be host or bare (got $PYMODE)";; esac
case "$SLOW" in 0|1) ;; *) die "--slow must be 0 or 1 (got $SLOW)";; esac
case "$PY38" in 0|1) ;; *) die "--py38 must be 0 or 1 (got $PY38)";; esac
[ "$(id -u)" -eq 0 ] || die "needs root (debootstrap, chroot and mounts); rerun with sudo"
SRC=$(cd "$(dirname "$0")/.." && pwd)
REF=${REF:-$(git -C "$SRC" rev-parse HEAD)}
git -C "$SRC" rev-parse --verify -q "$REF^{commit}" >/dev/null || die "no such commit: $REF"
[ -n "$(git -C "$SRC" status --porcelain --untracked-files=no)" ] && \
  say "note: $SRC has uncommitted changes; this tests the committed $(git -C "$SRC" rev-parse --short "$REF") only"
LOG=${LOG:-/tmp/telemoma-deb13-$(date -u +%Y%m%dT%H%M%SZ).log}
mkdir -p "$(dirname "$ROOTDIR")"
ROOTDIR=$(cd "$(dirname "$ROOTDIR")" && pwd)/$(basename "$ROOTDIR")
case "$ROOTDIR" in "$SRC"|"$SRC"/*) die "--root must be outside the repository ($SRC)";; /) die "--root must not be /";; esac

# 1. The root, once. The default variant (Debian's required + important packages) is what a fresh
# machine has; git and ca-certificates are CI's (it clones the project before it runs .ci/run).
if [ ! -f "$ROOTDIR/etc/debian_version" ]; then
  command -v debootstrap >/dev/null || { say "installing debootstrap"; apt-get install -y -qq debootstrap >/dev/null \
    || die "apt-get install debootstrap failed"; }
  [ -e /usr/share/debootstrap/scripts/"$SUITE" ] || die "this debootstrap does not know suite $SUITE (upgrade it)"
  say "debootstrap $SUITE into $ROOTDIR from $MIRROR (several minutes)"
  mkdir -p "$ROOTDIR"
  nice debootstrap --include=git,ca-certificates "$SUITE" "$ROOTDIR" "$MIRROR" \
    || die "debootstrap failed (see above); remove $ROOTDIR and rerun"
fi
say "root: $ROOTDIR (Debian $(cat "$ROOTDIR/etc/debian_version"))"
# The suite's updates and security archives, as on an installed machine (debootstrap writes the main one).
if [ ! -s "$ROOTDIR/etc/apt/sources.list.d/debian.sources" ]; then
  sec=${MIRROR%/debian}/debian-security
  cat > "$ROOTDIR/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $MIRROR
Suites: $SUITE $SUITE-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $sec
Suites: $SUITE-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  : > "$ROOTDIR/etc/apt/sources.list"
fi
cp -L /etc/resolv.conf "$ROOTDIR/etc/resolv.conf"
# This machine's trust store: certificates in its bundle that the root's lacks (e.g. a site's TLS proxy CA,
# without which pip cannot reach PyPI) become local CAs of the root, as they are of this machine.
HOST_BUNDLE=${SSL_CERT_FILE:-/etc/ssl/certs/ca-certificates.crt}
if [ -r "$HOST_BUNDLE" ] && command -v python3 >/dev/null; then
  mkdir -p "$ROOTDIR/usr/local/share/ca-certificates"
  n=$(python3 - "$HOST_BUNDLE" "$ROOTDIR/etc/ssl/certs/ca-certificates.crt" "$ROOTDIR/usr/local/share/ca-certificates" <<'PYEOF'
import os, re, sys
pem = re.compile(r"-----BEGIN CERTIFICATE-----.*?-----END CERTIFICATE-----", re.S)
host = pem.findall(open(sys.argv[1]).read())
root = set(pem.findall(open(sys.argv[2]).read())) if os.path.exists(sys.argv[2]) else set()
for f in os.listdir(sys.argv[3]):
    if f.startswith("telemoma-host-"):
        os.remove(os.path.join(sys.argv[3], f))
extra = [c for c in host if c not in root]
for i, c in enumerate(extra):
    with open(os.path.join(sys.argv[3], f"telemoma-host-{i:03d}.crt"), "w") as out:
        out.write(c + "\n")
print(len(extra))
PYEOF
)
  if [ "$n" != 0 ]; then
    chroot "$ROOTDIR" update-ca-certificates >/dev/null 2>&1 || die "update-ca-certificates failed in $ROOTDIR"
    say "this machine's trust store: $n certificate(s) the root lacked added as local CAs"
  fi
fi
grep -q localhost "$ROOTDIR/etc/hosts" 2>/dev/null || printf '127.0.0.1\tlocalhost\n::1\tlocalhost\n' > "$ROOTDIR/etc/hosts"

# 2. A fresh clone, with ../shared beside it (read-only, as CI has it), in a folder of this run's own
# (runs may overlap; the folders of runs no longer alive are removed).
for d in "$ROOTDIR"/root/ci-*; do
  [ -d "$d" ] || continue
  kill -0 "${d##*/ci-}" 2>/dev/null || rm -rf "$d"
done
CI_NAME=ci-$$
CI_DIR=$ROOTDIR/root/$CI_NAME
mkdir -p "$CI_DIR/shared"
say "cloning $(git -C "$SRC" log -1 --format='%h %s' "$REF" | cut -c1-100)"
git clone -q --no-hardlinks "$SRC" "$CI_DIR/telemoma"
git -C "$CI_DIR/telemoma" checkout -q "$REF"
SHARED=""
[ -d "$SRC/../shared" ] && SHARED=$(cd "$SRC/../shared" && pwd)

# 3. What the run sees of the host: the pyenv CPythons (--python host), read-only.
PYBINDS=()
if [ "$PYMODE" = host ]; then
  for v in 3.11 3.8; do
    d=$(ls -d /root/.pyenv/versions/"$v".* 2>/dev/null | sort -V | tail -1 || true)
    if [ -n "$d" ]; then PYBINDS+=("$d"); else say "note: no pyenv CPython $v on this host; the run goes without it"; fi
  done
fi
# (Their mount points stay as empty folders: removing one would unmount it under a run still going.)

if [ "$SHELL_ONLY" = 1 ]; then
  CMD="cd /root/$CI_NAME/telemoma && exec bash -i"
elif [ ${#PYARGS[@]} -gt 0 ]; then
  CMD="cd /root/$CI_NAME/telemoma && bash scripts/setup.sh && bash scripts/test.sh"$(printf ' %q' "${PYARGS[@]}")
else
  CMD="cd /root/$CI_NAME/telemoma && bash .ci/run"
fi
# Mounts live in a private mount namespace: they vanish with it, on success, failure or interrupt.
INNER=$(cat <<'EOF'
set -euo pipefail
R=$1; shift; shared=$1; shift; cmd=$1; shift; ci=$1; shift
mount --bind "$R" "$R"       # the root is a mount point, as / is on a machine (`ip netns exec` remounts it)
mount -t proc proc "$R/proc"
mount -t sysfs sys "$R/sys"
mount --bind /dev "$R/dev"
mount --bind /dev/pts "$R/dev/pts"
mount -t tmpfs -o mode=1777,size=2g shm "$R/dev/shm"      # chromium's shared memory
mount -t tmpfs -o mode=1777 tmp "$R/tmp"
if [ -n "$shared" ]; then mount --bind "$shared" "$R/root/$ci/shared"; mount -o remount,bind,ro "$R/root/$ci/shared"; fi
for d in "$@"; do
  mkdir -p "$R$d"; mount --bind "$d" "$R$d"; mount -o remount,bind,ro "$R$d"
done
exec chroot "$R" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM="${TERM:-dumb}" CI=true \
  PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
  TELEMOMA_SLOW="$TELEMOMA_SLOW" TELEMOMA_PY38="$TELEMOMA_PY38" $PASS_ENV bash -c "$cmd"
EOF
)
export TELEMOMA_SLOW=$SLOW TELEMOMA_PY38=$PY38
# Of this machine's environment (CI runs with it) only what says where the CA bundle and proxy are.
PASS_ENV=""
for v in SSL_CERT_FILE SSL_CERT_DIR PIP_CERT REQUESTS_CA_BUNDLE CURL_CA_BUNDLE GIT_SSL_CAINFO \
         http_proxy https_proxy no_proxy HTTP_PROXY HTTPS_PROXY NO_PROXY; do
  [ -n "${!v:-}" ] && PASS_ENV+=" $v=$(printf %q "${!v}")"
done
export PASS_ENV
if [ "$SHELL_ONLY" = 1 ]; then
  exec unshare -m --propagation private bash -c "$INNER" inner "$ROOTDIR" "$SHARED" "$CMD" "$CI_NAME" "${PYBINDS[@]}"
fi
say "running in trixie: $CMD (TELEMOMA_SLOW=$SLOW TELEMOMA_PY38=$PY38, python: $PYMODE${PYBINDS[*]:+ ${PYBINDS[*]}}); log: $LOG"
t0=$(date +%s)
rc=0
unshare -m --propagation private bash -c "$INNER" inner "$ROOTDIR" "$SHARED" "$CMD" "$CI_NAME" "${PYBINDS[@]}" \
  < /dev/null > "$LOG" 2>&1 || rc=$?
secs=$(( $(date +%s) - t0 ))
say "finished: exit $rc after ${secs} s ($(date -u +%FT%TZ)); commit $(git -C "$SRC" rev-parse --short "$REF")"
# The closing lines of each leg (pytest's summary lines, the 3.8 leg's skip notice, set-up errors).
grep -aE '^=+ .*(passed|failed|error|skipped|no tests ran).* =+$|\[py38\] SKIPPED|\[setup\] error|\[py38\] error' "$LOG" \
  | sed 's/^/[deb13]   /' || true
[ "$rc" = 0 ] || { say "last lines of $LOG:"; tail -25 "$LOG"; }
exit "$rc"
