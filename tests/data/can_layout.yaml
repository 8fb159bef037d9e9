# CAN frame layout of the test e-stop box and deadman pedal (tests/data/make_can_bags.py).
frames:
  - name: estop_box
    id: 0x101
    dlc: 2
    timeout: 0.1
    signals:
      estop: {byte: 0, bit: 0, active_low: true}
      reset: {byte: 0, bit: 1}
    counter: {byte: 1, bit: 0, length: 4}
  - name: pedal
    id: 0x102
    dlc: 1
    timeout: 0.1
    signals:
      deadman: {byte: 0, bit: 0}
