"""The offline transport: an in-memory bus in place of ROS, for the deterministic replay.

The robot interface's writers publish into it exactly as they would to rospy: each message is
serialised (the bytes ROS would send, header seq included) and recorded with the virtual time it
was sent; subscribers on the bus (the kinematic plant) get a deserialised copy at once, and state
the plant publishes reaches the interface's readers the same way. Nothing here reads a wall clock
or depends on thread timing: the clock is the replay's VirtualClock.
"""

import struct
from dataclasses import dataclass
from io import BytesIO
from typing import Any, Callable, Dict, List, Optional, Sequence

from .. import clock as _clock
from .graph import Requirement


@dataclass(frozen=True)
class Recorded:
    """One message as the robot would have received it."""

    topic: str
    t: float  # virtual time it was sent
    msgtype: str
    md5sum: str
    definition: str
    data: bytes  # serialised message (ROS 1 wire format, without the length prefix)


class _Port:
    def __init__(self, bus: "OfflineTransport", topic: str, msg_type: type) -> None:
        self.bus, self.topic, self.msg_type = bus, topic, msg_type
        self.seq = 0
        self.name = topic

    def publish(self, msg: Any) -> None:
        self.seq += 1
        if getattr(msg.__class__, "_has_header", False):
            msg.header.seq = self.seq
        buf = BytesIO()
        msg.serialize(buf)
        self.bus.sent(self.topic, self.msg_type, buf.getvalue())

    def publish_raw(self, payload: bytearray, header: bool = True) -> None:
        """An already serialised message (of a type with a header: its seq is at offset 0)."""
        self.seq += 1
        if header:
            struct.pack_into("<I", payload, 0, self.seq)
        self.bus.sent(self.topic, self.msg_type, bytes(payload))

    def get_num_connections(self) -> int:
        return 1  # the bus is always listening

    def unregister(self) -> None:
        pass


class _Subscription:
    def __init__(self, bus: "OfflineTransport", topic: str, entry: Any) -> None:
        self.bus, self.topic, self.entry = bus, topic, entry

    def unregister(self) -> None:
        subs = self.bus.subscribers.get(self.topic, [])
        if self.entry in subs:
            subs.remove(self.entry)


class _Service:
    """A service call that succeeds and answers with empty fields (the mux selection offline)."""

    def __init__(self, srv_type: type) -> None:
        self._response = getattr(srv_type, "_response_class", None)
        self.calls: List[Any] = []

    def __call__(self, *args: Any) -> Any:
        self.calls.append(args)
        return None if self._response is None else self._response()


class OfflineTransport:
    offline = True

    def __init__(self, clock: _clock.Clock, node: str = "/telemoma_offline") -> None:
        self.clock = clock
        self.node = node
        self.records: List[Recorded] = []
        self.subscribers: Dict[str, List[Any]] = {}
        self.taps: List[Callable[[str, Any], None]] = []  # see every command (the plant)

    # -- the robot side (what writers and readers call)
    def connect(self, node_name: str) -> None:
        pass

    def publisher(self, topic: str, msg_type: type) -> _Port:
        return _Port(self, topic, msg_type)

    def subscriber(self, topic: str, msg_type: type, callback: Callable[[Any], None], queue_size: int = 1) -> Any:
        entry = (msg_type, callback)
        self.subscribers.setdefault(topic, []).append(entry)
        return _Subscription(self, topic, entry)

    def service(self, name: str, srv_type: type) -> _Service:
        return _Service(srv_type)

    def node_name(self) -> str:
        return self.node

    def stamp(self) -> Any:
        import genpy

        return genpy.Time.from_sec(self.clock.now())

    def wait_for(self, requirements: Sequence[Requirement], timeout: float, robot: str) -> None:
        pass  # the bus has every topic

    def description(self, param: str) -> Optional[str]:
        return None  # the bundled description

    # -- the bus
    def sent(self, topic: str, msg_type: type, data: bytes) -> None:
        self.records.append(Recorded(topic, self.clock.now(), msg_type._type, msg_type._md5sum,
                                     msg_type._full_text, data))
        if self.taps or topic in self.subscribers:
            copy = msg_type().deserialize(data)
            for tap in self.taps:
                tap(topic, copy)
            self.deliver(topic, copy)

    def deliver(self, topic: str, msg: Any) -> None:
        """Hand `msg` to the bus's subscribers of `topic` (state from the plant)."""
        for _, cb in list(self.subscribers.get(topic, ())):
            cb(msg)


def write_bag(path: str, records: Sequence[Recorded]) -> None:
    """Write recorded commands to a ROS 1 bag (rosbags: no ROS install needed, nothing executed)."""
    import os

    from rosbags.rosbag1 import Writer

    if os.path.exists(path):
        os.remove(path)
    w = Writer(path)
    w.set_compression(Writer.CompressionFormat.BZ2)  # deterministic, and small enough to commit
    with w:
        conns: Dict[str, Any] = {}
        for r in records:
            c = conns.get(r.topic)
            if c is None:
                c = conns[r.topic] = w.add_connection(r.topic, _normal(r.msgtype), msgdef=r.definition, md5sum=r.md5sum,
                                                       callerid="/telemoma_offline")
            w.write(c, int(round(r.t * 1e9)), r.data)


def read_bag(path: str) -> List[Recorded]:
    """The messages of a command bag as raw bytes, in file order (rosbags: definitions are not run)."""
    from rosbags.rosbag1 import Reader

    out = []
    with Reader(path) as r:
        for conn, ts, data in r.messages():
            msgdef = conn.msgdef.data if hasattr(conn.msgdef, "data") else str(conn.msgdef)
            out.append(Recorded(conn.topic, ts / 1e9, conn.msgtype.replace("/msg/", "/"), conn.digest, msgdef,
                                bytes(data)))
    return out


def _normal(msgtype: str) -> str:
    """rosbags' type names: pkg/msg/Name."""
    pkg, name = msgtype.split("/")
    return f"{pkg}/msg/{name}"
