#!/usr/bin/env python3
"""Writes the seed corpus of the sensor_stream fuzz target (tests/fuzz/corpus/sensor_stream/).

An input is a stream of messages, each a little-endian uint16 length and that many bytes.
The seeds: every sensor_packets seed streamed after a first message that names a session
(so the fuzzer starts past the session check), and the shapes of issue 18 item 1: an empty
stream, a first message that does not parse, one without session_id, and valid messages
followed by garbage or by a length that runs past the end. Run by hand:
  tests/fuzz/make_stream_seeds.py tests/fuzz/corpus/sensor_packets tests/fuzz/corpus/sensor_stream
"""
import pathlib
import struct
import sys

FIRST = b"\x0a\x05ses-1"  # StreamSensorsRequest{session_id: "ses-1"}


def stream(*messages: bytes) -> bytes:
    return b"".join(struct.pack("<H", len(m)) + m for m in messages)


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    packets, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    count = 0

    def write(name: str, data: bytes) -> None:
        nonlocal count
        (out / name).write_bytes(data)
        count += 1

    for seed in sorted(packets.iterdir()):
        if seed.is_file() and seed.stat().st_size < 65536:
            write("after_first_" + seed.name, stream(FIRST, seed.read_bytes()))
    write("empty_stream", b"")
    write("first_only", stream(FIRST))
    write("first_undecodable", stream(b"\x0a\xff\x01"))
    write("first_without_session", stream(b"\x12\x00"))
    write("garbage_after_valid", stream(FIRST, FIRST, b"\xff\xff\xff\xff\x0f"))
    write("length_past_the_end", stream(FIRST) + struct.pack("<H", 500) + b"\x12\x05abc")
    print(f"wrote {count} seeds to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
