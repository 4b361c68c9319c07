"""Reads a zeronav recording with the `mcap` package (an independent reader) and prints what
the tests check, as one JSON object: every channel with its schema and message count, the
per-tick sequence numbers, the grid's cell values, the plans, the frames, a sample of the
JSON channels and the attachments. Usage: read_mcap.py FILE.mcap"""

import collections
import json
import struct
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

PROTOBUF_TOPICS = ["/map", "/scan", "/odom", "/tf", "/goal", "/plan", "/plan/raw", "/log",
                   "/obstacles", "/particles"]


def main(path):
    out = {"channels": {}, "frames": {}, "seqs": {}, "json": {}}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            out["channels"][ch.topic] = {
                "schema": schema.name if schema else None,
                "schema_encoding": schema.encoding if schema else None,
                "message_encoding": ch.message_encoding,
                "count": counts.get(cid, 0),
            }
        out["attachments"] = [a.name for a in reader.iter_attachments()]
        # the per-tick topics' sequence numbers, from zeronav's own bytes (first u64)
        for _, ch, msg in reader.iter_messages(topics=["/zeronav/odom", "/zeronav/scan"]):
            out["seqs"].setdefault(ch.topic, []).append(struct.unpack_from("<Q", msg.data)[0])
        for _, ch, msg in reader.iter_messages(topics=["/cmd_vel", "/latency"]):
            out["json"].setdefault(ch.topic, json.loads(msg.data))
        for _, ch, _, m in reader.iter_decoded_messages(topics=PROTOBUF_TOPICS):
            frame = getattr(m, "frame_id", None)
            if ch.topic == "/tf":
                # every parent -> child pair the tree had
                pairs = out["frames"].get("/tf", [])
                for t in m.transforms:
                    if [t.parent_frame_id, t.child_frame_id] not in pairs:
                        pairs.append([t.parent_frame_id, t.child_frame_id])
                frame = sorted(pairs)
            if ch.topic == "/obstacles":
                frame = sorted({e.frame_id for e in m.entities}) or None
            if frame is not None:
                out["frames"][ch.topic] = frame
            if ch.topic == "/map":
                cells = collections.Counter(struct.unpack(f"{len(m.data)}b", m.data))
                out["grid"] = {
                    "columns": m.column_count,
                    "rows": len(m.data) // m.row_stride,
                    "field": [m.fields[0].name, m.fields[0].type],
                    "cells": {str(k): v for k, v in sorted(cells.items())},
                }
            if ch.topic == "/plan":
                out.setdefault("plans", []).append([[p.position.x, p.position.y] for p in m.poses])
            if ch.topic == "/plan/raw":
                out["raw_plan"] = [[p.position.x, p.position.y] for p in m.poses]
            if ch.topic == "/scan":
                out["scan_beams"] = len(m.ranges)
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
