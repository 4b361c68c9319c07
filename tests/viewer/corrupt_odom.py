"""Copies a zeronav recording with one odometry message's pose.x set to NaN (the rest byte
for byte, attachments included), for the test that `launch replay --check` names it.
Usage: corrupt_odom.py IN.mcap OUT.mcap INDEX"""

import struct
import sys

from mcap.reader import make_reader
from mcap.writer import Writer


def main(src, dst, index):
    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        writer = Writer(out)
        writer.start()
        schemas, channels, n = {}, {}, 0
        for a in reader.iter_attachments():
            writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(channel.schema_id, 0), channel.metadata)
            data = msg.data
            if channel.topic == "/zeronav/odom":
                if n == index:
                    data = data[:24] + struct.pack("<d", float("nan")) + data[32:]
                n += 1
            writer.add_message(channels[channel.id], msg.log_time, data, msg.publish_time,
                               msg.sequence)
        writer.finish()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
