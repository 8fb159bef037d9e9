description: VR for the whole body, with the lab's CAN-bus e-stop box and deadman pedal gating all motion.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params: {gain: 1.0, gripper_mode: proportional}
  safety:
    type: can
    parts: []
    params:
      interface: socketcan     # any python-can interface
      channel: can0
      deadman: true            # motion only while the pedal is held
      layout: can_safety_layout   # frame ids and bits: configs/devices/can_safety_layout.yaml
      on_malformed: ignore     # or estop
