"""Write the CAN safety raw-stream regression bag (tests/data/can_session.bag) with `rosbags`.

Topic /telemoma/raw/can/frames (std_msgs/String), one CAN frame per message in candump form
(`101#0103`), in the layout of tests/data/can_layout.yaml: the e-stop box 0x101 (byte 0 bit 0 =
e-stop circuit closed, i.e. NOT pressed; bit 1 = reset; byte 1 low nibble = rolling counter) and
the pedal 0x102 (byte 0 bit 0 = deadman held), both every 20 ms. Session (s):

  0.0-1.0  box healthy, pedal held                 -> no e-stop, deadman held
  1.0-1.2  pedal released                          -> deadman released
  1.2-1.5  a frame with a wrong DLC and one with a skipped counter, pedal held again
  1.5-1.7  e-stop pressed                          -> e-stop
  1.7-2.0  e-stop released, 1.8 reset pulse        -> reset
  2.0-2.5  silence: both devices stop sending      -> e-stop latched by the heartbeat supervision
  2.5      one last frame from an unknown id (ignored) so the replay runs past the silence

Run: .venv/bin/python tests/data/make_can_bags.py
"""

import os
from typing import List, Tuple

from string_bag import write_string_bag

HERE = os.path.dirname(os.path.abspath(__file__))
T0 = 1000.0
TOPIC = "/telemoma/raw/can/frames"
PERIOD = 0.02


def session() -> List[Tuple[float, str]]:
    out: List[Tuple[float, str]] = []
    counter = 0
    k = 0
    while True:
        t = round(k * PERIOD, 6)
        if t >= 2.0 - 1e-9:
            break
        closed = 0 if 1.5 <= t < 1.7 else 1
        reset = 1 if 1.8 <= t < 1.84 else 0
        skip = abs(t - 1.3) < 1e-9
        if skip:
            counter = (counter + 1) % 16  # one frame lost: the next counter jumps by two
        box = bytes([closed | (reset << 1), counter])
        counter = (counter + 1) % 16
        out.append((t, "101#" + box.hex().upper()))
        pedal = 0 if 1.0 <= t < 1.2 else 1
        out.append((t + 0.001, f"102#{pedal:02X}"))
        if abs(t - 1.24) < 1e-9:
            out.append((t + 0.002, "102#0100"))  # wrong DLC
        k += 1
    out.append((2.5, "555#00"))
    return out


def write(path: str) -> None:
    write_string_bag(path, TOPIC, session(), T0)


if __name__ == "__main__":
    write(os.path.join(HERE, "can_session.bag"))
    print("wrote can_session.bag")
