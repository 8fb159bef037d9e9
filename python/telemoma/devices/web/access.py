"""Who may drive the robot through the page: the bind address and the access token.

- The server binds to loopback unless the config (`params.host`) or `telemoma teleop --host` names an
  address or a network interface (`wlan0`) to serve on, or `0.0.0.0` for every interface.
- A random token is created at every start and required in the client's hello, unless the config says
  `token: none` (then every start warns that anyone who reaches the port can drive the robot); a
  configured token (8-256 printable characters) is used as it is.
- The token is never logged: the page URLs with it are shown once on the terminal (stderr, when it is
  a terminal; with a QR code when the `segno` package is installed) and written to
  <cert_dir>/page-url.txt, which only the user can read (the log says where).
"""

import hmac
import ipaddress
import logging
import os
import secrets
import socket
import sys
from typing import List, Optional, TextIO

log = logging.getLogger("telemoma.web")

NO_TOKEN = "none"
URL_FILE = "page-url.txt"


def check_token_setting(device: str, token: str) -> None:
    """'' (create one), 'none', or an explicit token; DeviceError-worthy ValueError otherwise."""
    if token in ("", NO_TOKEN):
        return
    if len(token) < 8 or len(token) > 256 or not token.isprintable() or " " in token:
        raise ValueError("a token must be 8-256 printable characters without spaces, "
                         "or 'none' to serve without one (not recommended)")


def session_token(setting: str) -> str:
    """The token this server requires ('' = none)."""
    if setting == NO_TOKEN:
        return ""
    return setting or secrets.token_urlsafe(18)


def token_ok(required: str, given: str) -> bool:
    return not required or hmac.compare_digest(given.encode(), required.encode())


def resolve_host(host: str) -> str:
    """An address to bind: an IP address or host name as given, or a network interface's IPv4 address."""
    host = host.strip()
    if not host:
        raise ValueError("an empty host: use 127.0.0.1 (this machine only), an address, an interface or 0.0.0.0")
    try:
        ipaddress.ip_address(host)
        return host
    except ValueError:
        pass
    names = {n for _, n in socket.if_nameindex()} if hasattr(socket, "if_nameindex") else set()
    if host in names:
        addr = _interface_ipv4(host)
        if addr is None:
            raise ValueError(f"network interface {host} has no IPv4 address")
        return addr
    return host  # a host name: bind() says whether it is this machine's


def _interface_ipv4(name: str) -> Optional[str]:
    try:
        import netifaces  # netifaces-plus, already a dependency of rosgraph here
    except ImportError:
        netifaces = None
    if netifaces is not None:
        for a in netifaces.ifaddresses(name).get(netifaces.AF_INET, []):
            if a.get("addr"):
                return str(a["addr"])
        return None
    import fcntl
    import struct

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            packed = fcntl.ioctl(s.fileno(), 0x8915, struct.pack("256s", name.encode()[:15]))  # SIOCGIFADDR
        except OSError:
            return None
    return socket.inet_ntoa(packed[20:24])


def is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


def _qr(text: str) -> str:
    try:
        import segno
    except ImportError:
        return ""
    import io

    buf = io.StringIO()
    segno.make(text, error="l").terminal(out=buf, compact=True)
    return buf.getvalue()


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def announce(urls: List[str], token: str, cert_dir: str, fingerprint: str, out: Optional[TextIO] = None) -> str:
    """Show the page URLs (with the token) once on the terminal and in <cert_dir>/page-url.txt (0600).

    Returns the file's path. Nothing here goes through logging."""
    q = f"?token={token}" if token else ""
    lines = [u + q for u in urls]
    path = os.path.join(cert_dir, URL_FILE)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w") as fh:
            os.fchmod(fh.fileno(), 0o600)
            fh.write("\n".join(lines) + "\n")
    except OSError as exc:
        log.warning("cannot write %s (%s); the page URL is only on the terminal", path, exc)
    stream = out if out is not None else sys.stderr
    if out is None and not _is_terminal(stream):
        return path  # (roslaunch, CI: output that ends in log files) only the file has the token
    text = ["", "TeleMoMa teleop page (certificate SHA-256 " + fingerprint + "):"]
    text += ["  " + line for line in lines]
    best = next((line for line in lines if "127.0.0.1" not in line), lines[-1] if lines else "")
    qr = _qr(best) if best and token else ""
    if qr:
        text += [qr]
    text += [""]
    try:
        stream.write("\n".join(text) + "\n")
        stream.flush()
    except (OSError, ValueError):
        pass
    return path
