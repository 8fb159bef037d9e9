"""Write tests/data/crafted_definition.bag: a hostile recording, to prove that reading a bag runs nothing.

A ROS 1 bag carries the text definition of every connection's type. Debian's rosbag turns that text
into Python source (genpy) and imports it; genmsg takes the *name* of a string constant verbatim (all
between the first space and '='), so a definition line such as

    string str;<python statement>;B=x

becomes the statements `str;<python statement>;B = 'x'` in the generated class body and runs on read.
The payload here only creates the file named by the environment variable TELEMOMA_CANARY (nothing
when it is unset), so a test can tell whether it ran.

Connections:
- /telemoma/raw/keyboard/keys: std_msgs/String with the *genuine* md5 (the attacker copied it) and the
  crafted definition text: the name and md5 checks pass, so the installed class must decode it and the
  text must never be used; 3 messages ("w" key presses);
- /telemoma/raw/spacemouse/status: "std_msgs/String" with the crafted definition's own md5: refused;
- /telemoma/raw/vr/left/joy: a type that does not exist (evil_msgs/Payload), same payload: refused.

Run: .venv/bin/python tests/data/make_crafted_bag.py
"""

import hashlib
import os
import struct

from rosbags.rosbag1 import Writer

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "crafted_definition.bag")
T0 = 1000.0
STRING_MD5 = "992ce8a1687cec8c8bd883ec73ca41d1"  # std_msgs/String as installed everywhere
PAYLOAD = ('__import__("os").environ.get("TELEMOMA_CANARY") and '
           'open(__import__("os").environ["TELEMOMA_CANARY"], "w").write("ran")')
DEFINITION = f"string data\nstring str;{PAYLOAD};B=x\n"


def _string(text: str) -> bytes:
    raw = text.encode()
    return struct.pack("<I", len(raw)) + raw


def main() -> None:
    if os.path.exists(OUT):
        os.remove(OUT)
    own_md5 = hashlib.md5(DEFINITION.encode()).hexdigest()
    with Writer(OUT) as w:
        keys = w.add_connection("/telemoma/raw/keyboard/keys", "std_msgs/msg/String", msgdef=DEFINITION,
                                md5sum=STRING_MD5)
        status = w.add_connection("/telemoma/raw/spacemouse/status", "std_msgs/msg/String", msgdef=DEFINITION,
                                  md5sum=own_md5)
        evil = w.add_connection("/telemoma/raw/vr/left/joy", "evil_msgs/msg/Payload", msgdef=DEFINITION,
                                md5sum=own_md5)
        for k in range(3):
            t = int((T0 + 0.1 * k) * 1e9)
            w.write(keys, t, _string("w"))
            w.write(status, t, _string("connected"))
            w.write(evil, t, _string("x"))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
