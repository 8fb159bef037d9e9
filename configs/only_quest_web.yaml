description: A Meta Quest in its own browser (WebXR), no SteamVR - controllers drive the whole body.
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
