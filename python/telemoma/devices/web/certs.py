"""A self-signed TLS certificate for the phone/Quest page, created once and reused.

Phone browsers give motion sensors and WebXR only to secure (https) pages, so the teleop node serves
its page over TLS with a certificate it makes itself (the operator accepts it once per device). The
key never leaves the machine: it is written with mode 0600 next to the certificate.
"""

import datetime
import ipaddress
import logging
import os
import socket
import ssl
from typing import List, Tuple

log = logging.getLogger("telemoma.web")

CERT_NAME, KEY_NAME = "telemoma-web.crt", "telemoma-web.key"
VALID_DAYS = 825  # the longest validity Apple devices accept for a TLS server certificate


def default_cert_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "telemoma", "web")


def local_addresses() -> List[str]:
    """This machine's IPv4 addresses a phone on the same network could reach (best effort)."""
    addrs = {"127.0.0.1"}
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # no packet is sent: this only picks the outgoing interface
            addrs.add(s.getsockname()[0])
    except OSError:
        pass
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            addrs.add(str(info[4][0]))
    except OSError:
        pass
    return sorted(addrs)


def _usable(cert_path: str, key_path: str) -> bool:
    from cryptography import x509
    from cryptography.hazmat.primitives import serialization

    try:
        with open(cert_path, "rb") as f:
            cert = x509.load_pem_x509_certificate(f.read())
        with open(key_path, "rb") as f:
            serialization.load_pem_private_key(f.read(), password=None)
    except (OSError, ValueError, TypeError):
        return False
    now = datetime.datetime.now(datetime.timezone.utc)
    utc = getattr(cert, "not_valid_after_utc", None)  # cryptography >= 42; older ones return naive UTC
    not_after = utc if utc is not None else cert.not_valid_after.replace(tzinfo=datetime.timezone.utc)
    return not_after - now > datetime.timedelta(days=1)


def create_certificate(cert_path: str, key_path: str) -> None:
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    host = socket.gethostname() or "localhost"
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"TeleMoMa teleop on {host}"[:64])])
    sans: List[x509.GeneralName] = [x509.DNSName("localhost"), x509.DNSName(host)]
    sans += [x509.IPAddress(ipaddress.ip_address(a)) for a in local_addresses()]
    now = datetime.datetime.now(datetime.timezone.utc)
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=VALID_DAYS))
        .add_extension(x509.SubjectAlternativeName(sans), critical=False)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(x509.ExtendedKeyUsage([x509.oid.ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
        .sign(key, hashes.SHA256())
    )
    fd = os.open(key_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                  serialization.NoEncryption()))
    with open(cert_path, "wb") as f:
        f.write(cert.public_bytes(serialization.Encoding.PEM))


def ensure_certificate(cert_dir: str) -> Tuple[str, str]:
    """(certificate path, key path) in `cert_dir`, creating a new pair if none is usable there."""
    os.makedirs(cert_dir, mode=0o700, exist_ok=True)
    cert_path, key_path = os.path.join(cert_dir, CERT_NAME), os.path.join(cert_dir, KEY_NAME)
    if not _usable(cert_path, key_path):
        create_certificate(cert_path, key_path)
        log.info("created a self-signed certificate for the teleop page in %s", cert_dir)
    return cert_path, key_path


def fingerprint(cert_path: str) -> str:
    """SHA-256 fingerprint, for the operator to compare with what the browser shows."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes

    with open(cert_path, "rb") as f:
        cert = x509.load_pem_x509_certificate(f.read())
    return ":".join(f"{b:02X}" for b in cert.fingerprint(hashes.SHA256()))


def server_context(cert_path: str, key_path: str) -> ssl.SSLContext:
    """The TLS context of the page and remote servers: TLS 1.2 or newer, and no TLS 1.3 session tickets.

    A TLS 1.3 server sends its session tickets after the handshake, so they reach the client just as it
    writes its first request. A client that reads and writes one TLS connection from two threads (websockets'
    sync client: a reader thread, the caller writing) then runs OpenSSL's read and write on one connection at
    once, which OpenSSL does not allow: now and then the upgrade request is lost (the client waits out its
    open timeout) or its write fails with `[SSL] internal error`. These servers never resume sessions (one
    long-lived connection per device), so they send none, and the reader has nothing to process while the
    writer writes. (A TLS 1.2 ticket comes inside the handshake, before either thread starts.)
    """
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    ctx.minimum_version = ssl.TLSVersion.TLSv1_2
    ctx.num_tickets = 0
    ctx.load_cert_chain(cert_path, key_path)
    return ctx
