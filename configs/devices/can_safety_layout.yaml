# CAN frame layout of a lab e-stop box and deadman foot pedal (telemoma.devices.can_safety).
# Adapt the ids, bits and timeouts to your hardware; a device config points here with
# `params: {layout: can_safety_layout}`. Signals: estop, reset, deadman, left_engage, right_engage, mode.
frames:
  - name: estop_box
    id: 0x101            # standard 11-bit id (set `extended: true` for 29-bit ids)
    dlc: 2
    timeout: 0.1         # s: the box sends every 20 ms; silent longer -> e-stop latched
    signals:
      estop: {byte: 0, bit: 0, active_low: true}   # bit set = circuit closed; a cut wire reads as pressed
      reset: {byte: 0, bit: 1}                     # rising edge releases the latch
    counter: {byte: 1, bit: 0, length: 4}          # rolling counter: a stuck sender is detected
  - name: pedal
    id: 0x102
    dlc: 1
    timeout: 0.1
    signals:
      deadman: {byte: 0, bit: 0}
      left_engage: {byte: 0, bit: 1}
      right_engage: {byte: 0, bit: 2}
      mode: {byte: 0, bit: 4, length: 2}
