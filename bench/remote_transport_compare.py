"""Loopback round trip of a 250-byte message: an aiortc data channel against websockets over TLS.

aiortc is not a project dependency: run this from a scratch venv with `pip install aiortc numpy
websockets`, as `python bench/remote_transport_compare.py`. Measured here in two runs (docs/remote.md):
websockets p50 0.34-0.46 ms / p99 0.81-0.98 ms, aiortc (unordered, no retransmits) p50 0.67-0.69 ms /
p99 1.19-4.69 ms.
"""

import asyncio
import ssl
import subprocess
import tempfile
import time

import numpy as np

N = 1000
PAYLOAD = "x" * 250


async def rtc():
    from aiortc import RTCPeerConnection

    a, b = RTCPeerConnection(), RTCPeerConnection()
    ch = a.createDataChannel("act", ordered=False, maxRetransmits=0)
    got: asyncio.Queue = asyncio.Queue()

    @b.on("datachannel")
    def on_dc(dc):
        dc.on("message", dc.send)

    ch.on("message", lambda _m: got.put_nowait(time.perf_counter()))
    await a.setLocalDescription(await a.createOffer())
    await b.setRemoteDescription(a.localDescription)
    await b.setLocalDescription(await b.createAnswer())
    await a.setRemoteDescription(b.localDescription)
    while ch.readyState != "open":
        await asyncio.sleep(0.01)
    rtts = []
    for _ in range(N):
        t = time.perf_counter()
        ch.send(PAYLOAD)
        try:
            rtts.append(await asyncio.wait_for(got.get(), 1.0) - t)
        except asyncio.TimeoutError:
            pass
        await asyncio.sleep(0.005)
    await a.close()
    await b.close()
    return rtts


async def wss():
    from websockets.asyncio.client import connect
    from websockets.asyncio.server import serve

    d = tempfile.mkdtemp()
    subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
                    "-keyout", d + "/k", "-out", d + "/c", "-subj", "/CN=x", "-days", "1"], capture_output=True,
                   check=True)
    sctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    sctx.load_cert_chain(d + "/c", d + "/k")

    async def echo(ws):
        async for m in ws:
            await ws.send(m)

    srv = await serve(echo, "127.0.0.1", 0, ssl=sctx, compression=None)
    port = srv.sockets[0].getsockname()[1]
    cctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    cctx.check_hostname = False
    cctx.verify_mode = ssl.CERT_NONE
    rtts = []
    async with connect(f"wss://127.0.0.1:{port}", ssl=cctx, compression=None) as ws:
        for _ in range(N):
            t = time.perf_counter()
            await ws.send(PAYLOAD)
            await ws.recv()
            rtts.append(time.perf_counter() - t)
            await asyncio.sleep(0.005)
    srv.close()
    return rtts


if __name__ == "__main__":
    for name, f in (("aiortc data channel (DTLS/SCTP, unordered, no retransmit)", rtc), ("websockets TLS", wss)):
        r = np.array(asyncio.run(f())) * 1e3
        print(f"{name}: n={len(r)} p50 {np.percentile(r, 50):.2f} ms p99 {np.percentile(r, 99):.2f} ms")
