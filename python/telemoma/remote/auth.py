"""The remote channel's shared secret and the robot's certificate, as the operator checks them.

The robot side keeps a token file (mode 0600) created on first start; `telemoma remote serve` prints
the token once on stdout (never into a log). The token never crosses the network: the server sends a
random nonce, the client answers HMAC-SHA256(token, nonce | client id), the server compares in
constant time. The client checks the server's TLS certificate against a pinned copy or fingerprint,
or on first contact remembers its fingerprint (trust on first use) and refuses a changed one later.
"""

import hashlib
import hmac
import logging
import os
import secrets
import stat
from typing import Optional, Tuple

log = logging.getLogger("telemoma.remote")

TOKEN_BYTES = 32


class AuthError(RuntimeError):
    """A token or certificate problem; the message says what to do."""


def config_dir() -> str:
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return os.path.join(base, "telemoma", "remote")


def default_token_path() -> str:
    return os.path.join(config_dir(), "token")


def _check_private(path: str) -> None:
    mode = os.stat(path).st_mode
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise AuthError(f"{path} is readable by other users (mode {stat.S_IMODE(mode):o}): "
                        f"run `chmod 600 {path}` (and consider making a new token)")


def read_token(path: str) -> str:
    try:
        _check_private(path)
        with open(path, encoding="utf-8") as f:
            token = f.read().strip()
    except OSError as exc:
        raise AuthError(f"cannot read the remote token {path}: {exc.strerror or exc} (copy the token "
                        f"`telemoma remote serve` printed into this file, mode 0600)") from exc
    if len(token) < 16 or len(token) > 256 or not token.isprintable() or " " in token:
        raise AuthError(f"{path}: a token is 16-256 printable characters without spaces")
    return token


def ensure_token(path: str) -> Tuple[str, bool]:
    """(token, created now): the token in `path`, creating the file (0600) on first start."""
    if os.path.exists(path):
        return read_token(path), False
    os.makedirs(os.path.dirname(path) or ".", mode=0o700, exist_ok=True)
    token = secrets.token_urlsafe(TOKEN_BYTES)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(token + "\n")
    return token, True


def new_nonce() -> str:
    return secrets.token_hex(16)


def response(token: str, nonce: str, client_id: str) -> str:
    return hmac.new(token.encode(), f"{nonce}|{client_id}".encode(), hashlib.sha256).hexdigest()


def verify(token: str, nonce: str, client_id: str, mac: str) -> bool:
    return hmac.compare_digest(response(token, nonce, client_id).encode(), mac.encode())


# ------------------------------------------------------------------------- server certificate
def cert_fingerprint_der(der: bytes) -> str:
    return ":".join(f"{b:02X}" for b in hashlib.sha256(der).digest())


def _norm(fp: str) -> str:
    return fp.replace(":", "").strip().upper()


def known_hosts_path() -> str:
    return os.path.join(config_dir(), "known_robots")


def check_server_cert(der: Optional[bytes], where: str, pinned: str = "", known_hosts: str = "") -> str:
    """Raise AuthError unless the server's certificate (DER) is the expected one; returns its fingerprint.

    pinned: a fingerprint (hex, colons optional). Without one, `known_hosts` (host:port fingerprint
    lines) is consulted: the first contact is remembered, a changed certificate is refused."""
    if not der:
        raise AuthError(f"{where}: the server presented no TLS certificate")
    fp = cert_fingerprint_der(der)
    if pinned:
        if _norm(pinned) != _norm(fp):
            raise AuthError(f"{where}: certificate fingerprint {fp} is not the pinned one; refusing to connect")
        return fp
    path = known_hosts or known_hosts_path()
    lines = []
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            lines = [ln.split() for ln in f if ln.strip() and not ln.startswith("#")]
    for parts in lines:
        if len(parts) == 2 and parts[0] == where:
            if _norm(parts[1]) != _norm(fp):
                raise AuthError(f"{where}: the robot's certificate changed (now {fp}); if that is expected, "
                                f"remove its line from {path}, else someone may be in the middle")
            return fp
    os.makedirs(os.path.dirname(path) or ".", mode=0o700, exist_ok=True)
    with open(path, "a", encoding="utf-8") as f:
        f.write(f"{where} {fp}\n")
    log.warning("first connection to %s: remembered its certificate %s in %s (compare it with what "
                "`telemoma remote serve` printed)", where, fp, path)
    return fp
