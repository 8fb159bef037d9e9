# Terminal keyboard key map (telemoma.devices.keyboard). Each key drives one degree of freedom
# (paper, appendix B): while it is held the DoF moves at its speed below; release stops it.
#
# Actions:
#   <arm>.<x|y|z|roll|pitch|yaw><+|->   arm = left_arm, right_arm, or `arm` (the active arm)
#   base.<vx|vy|wz><+|->                 torso.z<+|->          head.<pan|tilt><+|->
#   <left_gripper|right_gripper|gripper>.toggle               (gripper = the active arm's)
#   arm.switch                           next assigned arm becomes the active arm
#   estop                                emergency stop (latched until reset)
#   reset                                release the e-stop latch (then re-engage each arm)
#   episode.<start|success|failure|discard>  while recording (--record): start an episode, end it
#                                        as a success or a failure, or throw it away
# Keys: a single character (case matters: "I" is shift+i) or one of space, tab, enter,
# backspace, esc, up, down, left, right, home, end, pageup, pagedown, insert, delete.
# Quote keys YAML would read as something else ("0", "[", "?").
# Actions for parts the keyboard is not assigned are ignored (and not printed).

speeds:                # at full key hold
  arm_linear: 0.05     # m/s
  arm_angular: 0.4     # rad/s
  base_linear: 0.25    # m/s
  base_angular: 0.6    # rad/s
  torso: 0.04          # m/s
  head: 0.6            # rad/s

timing:
  tap: 0.25            # s: a single press moves its DoF this long (one preset step)
  initial_delay: 0.7   # s: longest wait for the terminal's first auto-repeat of a held key
  repeat_timeout: 0.15 # s: no repeat for this long after repeats started = key released

keys:
  # base (w/s forward/back, a/d left/right, q/e turn)
  w: base.vx+
  s: base.vx-
  a: base.vy+
  d: base.vy-
  q: base.wz+
  e: base.wz-
  # torso
  r: torso.z+
  f: torso.z-
  # active arm: translation (i/k x, j/l y, u/o z), rotation with shift
  i: arm.x+
  k: arm.x-
  j: arm.y+
  l: arm.y-
  u: arm.z+
  o: arm.z-
  U: arm.roll+
  O: arm.roll-
  I: arm.pitch+
  K: arm.pitch-
  J: arm.yaw+
  L: arm.yaw-
  tab: arm.switch
  g: gripper.toggle
  "[": left_gripper.toggle
  "]": right_gripper.toggle
  # head
  left: head.pan+
  right: head.pan-
  up: head.tilt-
  down: head.tilt+
  # safety
  space: estop
  "0": reset
  # episodes (with --record)
  "1": episode.start
  "2": episode.success
  "3": episode.failure
  "4": episode.discard
