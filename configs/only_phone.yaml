description: Two phones, one per arm, each streaming its 6-DoF pose from its browser.
# The page is served on this machine only (127.0.0.1) unless you open it to the network: set
# `host:` below to the Wi-Fi interface or address the phones reach (e.g. wlan0), or run
# `telemoma teleop ... --host wlan0`. A random token is created at every start and required; the
# page URL with it is shown on the terminal (and in ~/.cache/telemoma/web/page-url.txt), never logged.
# See docs/security.md before serving on a shared network.
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
    params: {port: 8443, host: 127.0.0.1, silence_ms: 300, gain: 1.0}  # both phones share one server
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {port: 8443, host: 127.0.0.1, silence_ms: 300, gain: 1.0}  # (same port, host and token)
