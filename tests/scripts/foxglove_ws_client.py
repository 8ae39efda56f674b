#!/usr/bin/env python3
"""A Foxglove WebSocket client for the live view's test: connects to ws://ADDR (retrying
until the server listens, at most WAIT seconds), reads serverInfo and advertise, subscribes
to TOPIC, and counts the messages received on it until the server closes the connection.

Usage: foxglove_ws_client.py ADDR TOPIC WAIT_S   (TOPIC '*': subscribe to every channel, as a
viewer with the whole layout open does; the counts are then of /joint_states)

Prints one JSON line: {"server": name, "channels": [topics], "received": n, "first_ns": t,
"last_ns": t, "joints": k (joints in the first message, when it decodes as JointStates)}.
"""
import asyncio
import json
import struct
import sys
import time

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
import base64


def decoder(schema_name, schema_b64):
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


async def main(addr, topic, wait_s):
    deadline = time.monotonic() + wait_s
    while True:
        try:
            ws = await websockets.connect(f"ws://{addr}", subprotocols=["foxglove.sdk.v1"], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)
    out = {"server": None, "channels": [], "received": 0, "first_ns": None, "last_ns": None, "joints": None}
    cls = None
    subscribed = False
    try:
        async for frame in ws:
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "serverInfo":
                    out["server"] = msg.get("name")
                elif msg.get("op") == "advertise":
                    for ch in msg["channels"]:
                        out["channels"].append(ch["topic"])
                        if topic == "*" and ch["topic"] != "/joint_states":
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1000 + ch["id"], "channelId": ch["id"]}]}))
                            out["bytes_other"] = 0
                        want = topic in ("*", ch["topic"]) and ch["topic"] == (topic if topic != "*" else "/joint_states")
                        if want and not subscribed:
                            if ch.get("encoding") == "protobuf":
                                cls = decoder(ch["schemaName"], ch["schema"])
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch["id"]}]}))
                            subscribed = True
            elif frame and frame[0] == 0x01:
                sub, ts = struct.unpack_from("<IQ", frame, 1)
                if sub != 1:
                    out["bytes_other"] = out.get("bytes_other", 0) + len(frame)
                    continue
                out["received"] += 1
                out["first_ns"] = ts if out["first_ns"] is None else out["first_ns"]
                out["last_ns"] = ts
                if out["joints"] is None and cls is not None:
                    out["joints"] = len(cls.FromString(frame[13:]).joints)
    except websockets.exceptions.ConnectionClosed:
        pass
    print(json.dumps(out))


if __name__ == "__main__":
    asyncio.run(main(sys.argv[1], sys.argv[2], float(sys.argv[3])))
