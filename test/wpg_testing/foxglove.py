"""A plain Foxglove WebSocket client (subprotocol foxglove.websocket.v1, or its successor
foxglove.sdk.v1: the only one foxglove-sdk 0.30 accepts, same messages) for the bridge's test and
bench/ros.py: it reads serverInfo and the advertised channels, subscribes, and collects the
binary message frames (opcode 1, subscription id u32 LE, log time u64 LE, payload)."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import threading
import time

#: what the Foxglove app offers; foxglove-sdk 0.30 answers HTTP 400 to foxglove.websocket.v1 alone
SUBPROTOCOLS = ("foxglove.websocket.v1", "foxglove.sdk.v1")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def foxglove_client(port: int, topics, seconds: float, stop: threading.Event | None = None):
    """(serverInfo, channels by topic, {topic: [(monotonic, log_ns, payload)]}) of ``seconds``
    (or until ``stop`` is set) subscribed to ``topics`` (None: every channel advertised within
    2 s of connecting)."""
    import websockets

    uri = f"ws://127.0.0.1:{port}"
    for _ in range(100):  # the server starts with the node
        try:
            ws = await websockets.connect(uri, subprotocols=list(SUBPROTOCOLS), max_size=None)
            break
        except OSError:
            await asyncio.sleep(0.1)
    else:
        raise AssertionError(f"no server on {uri}")
    async with ws:
        assert ws.subprotocol in SUBPROTOCOLS
        info = json.loads(await ws.recv())
        assert info["op"] == "serverInfo"
        channels: dict[str, dict] = {}
        deadline = time.monotonic() + (2.0 if topics is None else 10.0)
        while (topics is None or not set(topics) <= set(channels)) and time.monotonic() < deadline:
            try:
                msg = await asyncio.wait_for(ws.recv(), max(deadline - time.monotonic(), 0.01))
            except TimeoutError:
                break
            if isinstance(msg, str) and json.loads(msg)["op"] == "advertise":
                channels.update({c["topic"]: c for c in json.loads(msg)["channels"]})
        topics = list(channels) if topics is None else list(topics)
        subs = {i: topics[i] for i in range(len(topics))}
        await ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [
                        {"id": i, "channelId": channels[t]["id"]} for i, t in subs.items()
                    ],
                }
            )
        )
        got: dict[str, list] = {t: [] for t in topics}
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (stop is not None and stop.is_set()):
            try:
                msg = await asyncio.wait_for(ws.recv(), min(max(end - time.monotonic(), 0.01), 0.1))
            except TimeoutError:
                continue
            if isinstance(msg, bytes) and msg[0] == 1:
                sub, log_ns = struct.unpack_from("<IQ", msg, 1)
                got[subs[sub]].append((time.monotonic(), log_ns, bytes(msg[13:])))
        return info, channels, got
