"""Write the keyboard raw-stream regression bag (tests/data/keyboard_session.bag) with `rosbags`.

The bag is a scripted terminal session in the keyboard raw stream format: topic
/telemoma/raw/keyboard/keys (std_msgs/String), each message the bytes one terminal read returned
(latin-1). Terminal timing as a desktop sends it: a key once, then after 0.5 s auto-repeat every
33 ms while held. Session (seconds from the start):

  0.00        w tapped (base forward)                 -> moves for `tap`, then stops
  1.00-2.50   w held (repeats from 1.50 to 2.50)      -> steady forward; stops after release
  3.00        i tapped (active arm +x)                -> the left arm engages, moves for `tap`
  4.00-5.00   i held (repeats from 4.50 to 5.00)      -> left arm +x, engaged while held
  5.50        tab (active arm -> right), then u held 5.60-6.30 (repeats from 5.90) -> right arm +z
  6.60        g (toggle the active arm's gripper), 6.80 up arrow (head tilt-)
  7.00        space: emergency stop
  7.50        w held 7.50-8.00 (repeats from 7.60)    -> no motion: e-stop latched
  8.20        0: reset
  8.50        q tapped (base turn left)               -> moves again after the reset

Run: .venv/bin/python tests/data/make_keyboard_bags.py
"""

import os
from typing import List, Tuple

from string_bag import write_string_bag

HERE = os.path.dirname(os.path.abspath(__file__))
T0 = 1000.0
TOPIC = "/telemoma/raw/keyboard/keys"
REPEAT = 0.033


def held(key: str, t0: float, first_repeat: float, end: float) -> List[Tuple[float, str]]:
    out = [(t0, key)]
    t = first_repeat
    while t <= end + 1e-9:
        out.append((t, key))
        t += REPEAT
    return out


def session() -> List[Tuple[float, str]]:
    ev: List[Tuple[float, str]] = [(0.0, "w")]
    ev += held("w", 1.0, 1.5, 2.5)
    ev.append((3.0, "i"))
    ev += held("i", 4.0, 4.5, 5.0)
    ev.append((5.5, "\t"))
    ev += held("u", 5.6, 5.9, 6.3)
    ev += [(6.6, "g"), (6.8, "\x1b[A"), (7.0, " ")]
    ev += held("w", 7.5, 7.6, 8.0)
    ev += [(8.2, "0"), (8.5, "q"), (9.0, "x")]  # x: unbound, marks the end
    return sorted(ev)


def write(path: str) -> None:
    write_string_bag(path, TOPIC, session(), T0)


if __name__ == "__main__":
    write(os.path.join(HERE, "keyboard_session.bag"))
    print("wrote keyboard_session.bag")
