"""The terminal keyboard device: terminal.py (keys, cbreak mode, held keys), keymap.py (the key
map file) and device.py (the device)."""

from .device import PARAMS, KeyboardDevice
from .keymap import Binding, Keymap, keymap_path, load_keymap, parse_action, parse_keymap
from .terminal import KeyTracker, TerminalMode, decode_keys, key_label

__all__ = ["PARAMS", "Binding", "KeyTracker", "KeyboardDevice", "Keymap", "TerminalMode", "decode_keys",
           "key_label", "keymap_path", "load_keymap", "parse_action", "parse_keymap"]
