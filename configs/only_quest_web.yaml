description: A Meta Quest in its own browser (WebXR), no SteamVR - controllers drive the whole body.
# Served on this machine only (127.0.0.1) until `host:` names the interface the headset reaches
# (e.g. wlan0) or `telemoma teleop ... --host wlan0`. A random token is created at every start and
# required; open the URL shown on the terminal (also in ~/.cache/telemoma/web/page-url.txt).
# docs/security.md explains the defaults.
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      port: 8443         # open https://<this machine>:8443/quest?token=... in the Quest's browser
      host: 127.0.0.1    # loopback: set the headset's network interface or address to use it
      silence_ms: 300    # no frame for this long disengages the arms and stops the base (at once)
      max_age_ms: 200    # a frame older than this when it is processed is dropped (a backlog never drives)
      gain: 1.0
      gripper_mode: proportional
