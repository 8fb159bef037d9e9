description: The bundled demo - a recorded two-handed whole-body VR session (tests/data/demo_session.bag)
  replayed through the VR parser - grips engage the arms, triggers close the grippers, the left stick
  drives the base and the right stick the torso and base yaw. `telemoma demo` resolves the relative
  bag path against the project root.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      source: bag
      bag: tests/data/demo_session.bag
