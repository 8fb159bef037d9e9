"""Turns off a network interface's segmentation and checksum offloads (the legacy SIOCETHTOOL
ioctl, what `ethtool -K DEV tx off sg off tso off gso off gro off` does, without needing ethtool).

The userspace impairment link (impair.py) forwards frames with AF_PACKET sockets: with offloads on,
a veth would hand it 64 KB TCP super-packets with unfinished checksums, which it could neither
re-send (larger than the MTU) nor lose one wire packet at a time.
"""

import ctypes
import fcntl
import socket
import struct
from typing import Dict

SIOCETHTOOL = 0x8946
_GET_SET = {  # feature: (ETHTOOL_G..., ETHTOOL_S...)
    "tx-checksum": (0x16, 0x17),
    "scatter-gather": (0x18, 0x19),
    "tso": (0x1E, 0x1F),
    "gso": (0x23, 0x24),
    "gro": (0x2B, 0x2C),
}
_OFF_ORDER = ("tso", "gso", "gro", "scatter-gather", "tx-checksum")


def _ioctl(dev: str, cmd: int, data: int = 0) -> int:
    if len(dev.encode()) >= 16:
        raise ValueError(f"interface name too long: {dev!r}")
    val = ctypes.create_string_buffer(struct.pack("II", cmd, data), 8)
    ifreq = struct.pack("16sP", dev.encode(), ctypes.addressof(val)).ljust(40, b"\0")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        fcntl.ioctl(s.fileno(), SIOCETHTOOL, ifreq)
    return int(struct.unpack("II", val.raw)[1])


def features(dev: str) -> Dict[str, bool]:
    return {name: bool(_ioctl(dev, get)) for name, (get, _set) in _GET_SET.items()}


def disable(dev: str) -> Dict[str, bool]:
    """Turns the offloads off on `dev` (in this network namespace); returns what is still on
    (all False when it worked). OSError if the ioctl is refused (not root, no such interface)."""
    for name in _OFF_ORDER:
        _ioctl(dev, _GET_SET[name][1], 0)
    return features(dev)
