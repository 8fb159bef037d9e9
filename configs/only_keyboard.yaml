description: The keyboard drives everything, one key per degree of freedom.
devices:
  keys:
    type: keyboard
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso, head]
    params:
      keymap: keyboard_keymap.yaml   # configs/devices/keyboard_keymap.yaml: keys, speeds, hold timing
      rate_hz: 50
