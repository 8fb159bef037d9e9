description: A Meta Quest in its own browser (WebXR), no SteamVR - controllers drive the whole body.
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      port: 8443         # open https://<this machine>:8443/quest in the Quest's browser
      silence_ms: 300    # no frame for this long disengages the arms and stops the base
      gain: 1.0
      gripper_mode: proportional
