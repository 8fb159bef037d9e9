"""Reading a 3Dconnexion SpaceMouse over HID (hidapi's own hidraw backend), decoded with
pyspacemouse's device descriptions (REP-103 axes), and what to tell the user when none is found."""

import glob
import os
from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
UDEV_HINT = ('add a udev rule, e.g. /etc/udev/rules.d/99-spacemouse.rules: '
             'KERNEL=="hidraw*", ATTRS{idVendor}=="256f", MODE="0666" (and "046d" for older models)')


@dataclass
class HidReport:
    """A SpaceMouse's decoding rules (from pyspacemouse's device table, REP-103 axes)."""

    name: str
    vendor_id: int
    product_id: int
    axis_scale: float
    mappings: Dict[str, Tuple[int, int, int, int]]  # axis -> (report id, byte1, byte2, sign)
    buttons: List[Tuple[int, int, int]]  # (report id, byte, bit)

    def decode(self, data: Sequence[int], axes: np.ndarray, buttons: List[int]) -> None:
        """Update `axes` / `buttons` in place from one HID input report."""
        if not data:
            return
        rid = data[0]
        for i, ax in enumerate(AXES):
            ch, b1, b2, sign = self.mappings[ax]
            if rid == ch and b2 < len(data):
                raw = data[b1] | (data[b2] << 8)
                if raw >= 32768:
                    raw -= 65536
                axes[i] = sign * raw / self.axis_scale
        for i, (ch, byte, bit) in enumerate(self.buttons):
            if rid == ch and byte < len(data):
                buttons[i] = 1 if data[byte] & (1 << bit) else 0


def known_models() -> List[HidReport]:
    import pyspacemouse

    out = []
    for spec in pyspacemouse.get_device_specs().values():
        s = pyspacemouse.apply_axis_convention(spec, pyspacemouse.AxisConvention.ROS)
        maps = {ax: (m.channel, m.byte1, m.byte2, m.scale) for ax, m in s.mappings.items()}
        btns = [(b.channel, b.byte, b.bit) for b in s.button_specs if b.channel is not None]
        out.append(HidReport(s.name, s.vendor_id, s.product_id, float(s.axis_scale), maps, btns))
    return out


def find_spacemice() -> List[Tuple[str, HidReport]]:
    """(HID path, model) of every connected SpaceMouse, in a stable order."""
    import hid

    models = {(m.vendor_id, m.product_id): m for m in known_models()}
    found: Dict[str, HidReport] = {}
    for d in hid.enumerate():
        m = models.get((d.get("vendor_id"), d.get("product_id")))
        if m is None:
            continue
        # A receiver may expose several interfaces; the 6-DoF one is usage page 1 (generic desktop).
        if d.get("usage_page") not in (None, 0, 1):
            continue
        raw = d["path"]
        path = str(raw, "utf-8", "replace") if isinstance(raw, bytes) else str(raw)
        found.setdefault(path, m)
    return sorted(found.items())


class _HidHandle:
    """One open SpaceMouse; read() raises OSError once it is unplugged."""

    def __init__(self, path: str, model: HidReport) -> None:
        import hid

        self.path, self.model = path, model
        self.dev = hid.device()
        self.dev.open_path(path.encode())
        self.dev.set_nonblocking(1)

    def read_all(self, axes: np.ndarray, buttons: List[int], limit: int = 64) -> None:
        for _ in range(limit):
            data = self.dev.read(64)
            if not data:
                return
            self.model.decode(data, axes, buttons)

    def close(self) -> None:
        try:
            self.dev.close()
        except (OSError, ValueError):
            pass




def probe_hint() -> str:
    nodes = sorted(glob.glob("/dev/hidraw*"))
    if not nodes:
        return "no /dev/hidraw* devices (plugged in? in a container, pass the device through)"
    denied = [n for n in nodes if not os.access(n, os.R_OK)]
    if denied:
        return f"no permission to read {', '.join(denied)}: {UDEV_HINT}"
    return f"none of {', '.join(nodes)} is a SpaceMouse"
