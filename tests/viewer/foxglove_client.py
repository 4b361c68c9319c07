"""A Foxglove WebSocket client (protocol foxglove.sdk.v1) for the viewer's live test: connects
to ws://127.0.0.1:PORT, lists the advertised channels, subscribes to some, publishes goals on
/goal as the 3D panel does (geometry_msgs/PoseStamped in JSON), and prints one JSON object:
the server's name and capabilities, the channels (topic -> schema), how many messages came on
each subscribed channel, and the /log texts it saw. Usage:
foxglove_client.py PORT SECONDS X,Y [X,Y ...]   (each goal sent one second after the last)

It also reads the parameters, sets local_planner.max_v to -1 (refused), to 0.4, and
local_planner.alpha to 2.0 at once, and keeps every /cmd_vel v_x and alpha it receives after
the server's answer, and the answers."""

import asyncio
import json
import struct
import sys

import websockets

# Commands reach this client after the viewer samples and forwards them: on a machine busy
# with other tests, one made before the change can arrive this long after the server's answer.
SETTLE_S = 1.5

SUBSCRIBE = ["/odom", "/map", "/scan", "/tf", "/log", "/cmd_vel", "/latency"]


def pose_stamped(x, y):
    return {"header": {"frame_id": "map", "stamp": {"sec": 0, "nsec": 0}},
            "pose": {"position": {"x": x, "y": y, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}


async def main(port, seconds, goals):
    out = {"channels": {}, "received": {}, "logs": [], "v_after_set": [], "alpha_after_set": [],
           "alpha_before_set": [], "parameters": {}}
    uri = f"ws://127.0.0.1:{port}"
    loop = asyncio.get_running_loop()
    started = loop.time()
    while True:  # the viewer starts listening once the launcher has started it
        try:
            ws = await websockets.connect(uri, subprotocols=["foxglove.sdk.v1"], max_size=None)
            break
        except OSError:
            if loop.time() - started > 60:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        subscriptions = {}
        deadline = loop.time() + seconds
        next_goal = loop.time() + 1.0
        advertised = False
        while loop.time() < deadline:
            if advertised and goals and loop.time() >= next_goal:
                x, y = goals.pop(0)
                payload = json.dumps(pose_stamped(x, y)).encode()
                await ws.send(b"\x01" + struct.pack("<I", 1) + payload)
                next_goal = loop.time() + 1.0
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=0.1)
            except asyncio.TimeoutError:
                continue
            except websockets.ConnectionClosed:
                break  # the run ended
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["op"] == "serverInfo":
                    out["name"] = m["name"]
                    out["capabilities"] = m["capabilities"]
                    out["supportedEncodings"] = m.get("supportedEncodings", [])
                elif m["op"] == "parameterValues":
                    out["parameters"][m.get("id") or "update"] = {
                        p["name"]: p.get("value") for p in m["parameters"]}
                    if m.get("id") == "set":
                        out["set_at"] = loop.time()
                elif m["op"] == "advertise":
                    subs = []
                    for c in m["channels"]:
                        out["channels"][c["topic"]] = c["schemaName"]
                        if c["topic"] in SUBSCRIBE:
                            sid = len(subscriptions) + 1
                            subscriptions[sid] = c["topic"]
                            subs.append({"id": sid, "channelId": c["id"]})
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    if not advertised:
                        await ws.send(json.dumps({"op": "advertise", "channels": [
                            {"id": 1, "topic": "/goal", "encoding": "json",
                             "schemaName": "geometry_msgs/PoseStamped"}]}))
                        advertised = True
                        await ws.send(json.dumps({"op": "getParameters", "parameterNames": [],
                                                  "id": "get"}))
                        await ws.send(json.dumps({"op": "setParameters", "id": "set",
                                                  "parameters": [
                            {"name": "local_planner.max_v", "value": -1.0, "type": "float64"},
                            {"name": "local_planner.max_v", "value": 0.4, "type": "float64"},
                            {"name": "local_planner.alpha", "value": 2.0, "type": "float64"}]}))
            elif msg[0] == 1:
                sid = struct.unpack_from("<I", msg, 1)[0]
                topic = subscriptions.get(sid, "?")
                out["received"][topic] = out["received"].get(topic, 0) + 1
                if topic == "/cmd_vel":
                    command = json.loads(msg[13:])
                    if "set_at" not in out:
                        out["alpha_before_set"].append(command["alpha"])
                    elif loop.time() > out["set_at"] + SETTLE_S:
                        out["v_after_set"].append(command["v_x"])
                        out["alpha_after_set"].append(command["alpha"])
                if topic == "/log":
                    # foxglove.Log's message is field 3, a UTF-8 string
                    out["logs"].append(msg[13:].decode("utf-8", "replace"))
    print(json.dumps(out))


if __name__ == "__main__":
    port, seconds = int(sys.argv[1]), float(sys.argv[2])
    goals = [tuple(float(v) for v in g.split(",")) for g in sys.argv[3:]]
    asyncio.run(main(port, seconds, goals))
