"""A ROS subscriber that connects to a topic's publishers and then never reads (a node behind a
congested link, a stopped `rostopic echo`): it speaks TCPROS itself so it can make its receive
buffer tiny (the stall shows within seconds) and stop reading right after the handshake.

Run: python stalled_subscriber.py TOPIC TYPE MD5   (ROS_MASTER_URI from the environment);
prints "connected N" once its N connections are up, then sleeps until killed.
"""

import os
import socket
import struct
import sys
import time
import xmlrpc.client

CALLER = "/telemoma_stalled_subscriber"


def _header(fields):
    body = b"".join(struct.pack("<I", len(f)) + f for f in (f"{k}={v}".encode() for k, v in fields.items()))
    return struct.pack("<I", len(body)) + body


def _recv_exact(sock, n):
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise ConnectionError("publisher closed the connection during the handshake")
        data += chunk
    return data


def main(topic, msgtype, md5):
    master = xmlrpc.client.ServerProxy(os.environ.get("ROS_MASTER_URI", "http://localhost:11311"))
    code, msg, pubs = master.registerSubscriber(CALLER, topic, msgtype, "http://127.0.0.1:9/")
    if code != 1 or not pubs:
        print(f"no publishers of {topic}: {msg}", flush=True)
        return 1
    socks = []
    for uri in pubs:
        code, msg, proto = xmlrpc.client.ServerProxy(uri).requestTopic(CALLER, topic, [["TCPROS"]])
        if code != 1:
            continue
        _, host, port = proto
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)  # before connect: the window stays small
        s.connect((host, port))
        s.sendall(_header({"callerid": CALLER, "topic": topic, "type": msgtype, "md5sum": md5, "tcp_nodelay": "1"}))
        (n,) = struct.unpack("<I", _recv_exact(s, 4))
        _recv_exact(s, n)  # the publisher's header; from now on nothing is read
        socks.append(s)
    print(f"connected {len(socks)}", flush=True)
    while True:
        time.sleep(3600)


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
