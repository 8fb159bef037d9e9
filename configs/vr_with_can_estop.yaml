description: VR for the whole body, with the lab's CAN-bus e-stop box and deadman pedal gating all motion.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
  safety:
    type: can
    parts: []
    params:
      deadman: true
