#!/usr/bin/env python3
"""Writes the seed corpora of the two network fuzz targets (tests/fuzz/fuzz_sensor_stream.cpp
and fuzz_viewer_requests.cpp) into CORPUS/sensor_stream/ and CORPUS/viewer_requests/.

sensor_stream: an input is a stream of messages, each a little-endian uint16 length and that
many bytes. The seeds: every CORPUS/sensor_packets seed streamed after a first message that
names a session (so the fuzzer starts past the session check), and the shapes of issue 18
item 1: an empty stream, a first message that does not parse, one without session_id, valid
messages followed by garbage or by a length that runs past the end.

viewer_requests: each input is read three ways: as an HTTP request, as WebSocket frames from
a client, and as a control message's text. The seeds: the requests a browser and the
hostile ones of issue 18 item 0 make (absolute, "//", "..", encoded, backslashes, NUL, the
API with and without the token, an upgrade), masked client frames carrying each control
message (also fragmented, a ping, a close, a binary frame, an unmasked one), and the control
messages as text.

Run by hand after a wire change:  tests/fuzz/make_network_seeds.py tests/fuzz/corpus
"""
import json
import pathlib
import struct
import sys


class Corpus:
    """A seed folder, counted."""

    def __init__(self, path: pathlib.Path):
        self.path, self.count = path, 0
        path.mkdir(parents=True, exist_ok=True)

    def write(self, name: str, data: bytes) -> None:
        (self.path / name).write_bytes(data)
        self.count += 1


FIRST = b"\x0a\x05ses-1"  # StreamSensorsRequest{session_id: "ses-1"}


def stream(*messages: bytes) -> bytes:
    return b"".join(struct.pack("<H", len(m)) + m for m in messages)


TOKEN = "fuzz-token-5e2a"  # fuzz_viewer_requests.cpp's kToken


def request(target: str, method: str = "GET", headers: str = "") -> bytes:
    return f"{method} {target} HTTP/1.1\r\nHost: 127.0.0.1\r\n{headers}\r\n".encode()


def frame(opcode: int, payload: bytes, fin: bool = True, masked: bool = True) -> bytes:
    head = bytes([(0x80 if fin else 0) | opcode])
    n = len(payload)
    mask_bit = 0x80 if masked else 0
    if n < 126:
        head += bytes([mask_bit | n])
    elif n < 65536:
        head += bytes([mask_bit | 126]) + struct.pack(">H", n)
    else:
        head += bytes([mask_bit | 127]) + struct.pack(">Q", n)
    if not masked:
        return head + payload
    key = b"\x37\xfa\x21\x3d"
    return head + key + bytes(b ^ key[i % 4] for i, b in enumerate(payload))


CONTROL = {
    "hello": {"type": "hello", "version": 1},
    "hello_old": {"type": "hello", "version": 0},
    "subscribe_default": {"type": "subscribe"},
    "subscribe_session": {"type": "subscribe", "session": "ses-1"},
    "subscribe_map": {"type": "subscribe", "map": "map-1"},
    "subscribe_both": {"type": "subscribe", "session": "a", "map": "b"},
    "ack": {"type": "ack", "tiles": [[0, 0, 0, 1], [-3, 2, 1, 7], [2147483647, 0, -2147483648, 4294967295]]},
    "ack_bad": {"type": "ack", "tiles": [[0, 0, 0]]},
    "unknown": {"type": "zoom"},
}


def stream_seeds(packets: pathlib.Path, out: Corpus) -> None:
    write = out.write
    for seed in sorted(packets.iterdir()):
        if seed.is_file() and seed.stat().st_size < 65536:
            write("after_first_" + seed.name, stream(FIRST, seed.read_bytes()))
    write("empty_stream", b"")
    write("first_only", stream(FIRST))
    write("first_undecodable", stream(b"\x0a\xff\x01"))
    write("first_without_session", stream(b"\x12\x00"))
    write("garbage_after_valid", stream(FIRST, FIRST, b"\xff\xff\xff\xff\x0f"))
    write("length_past_the_end", stream(FIRST) + struct.pack("<H", 500) + b"\x12\x05abc")


def viewer_seeds(out: Corpus) -> None:
    write = out.write
    targets = {
        "root": "/", "index": "/index.html", "asset": "/assets/app.js", "query": "/?session=ses-1",
        "abs": "//etc/hostname", "abs3": "///etc/hostname", "abs_encoded": "/%2Fetc%2Fhostname",
        "up": "/../secret.txt", "up_encoded": "/%2e%2e/secret.txt", "up_mixed": "/assets/.%2E/../secret.txt",
        "backslash": "/assets\\..\\..\\secret.txt", "backslash_encoded": "/assets%5C..%5Csecret.txt",
        "nul": "/index.html%00.js", "hidden": "/.hidden", "symlink_out": "/out.txt",
        "double_encoded": "/%252e%252e/secret.txt", "absolute_form": "http://127.0.0.1//etc/hostname",
        "api_no_token": "/api/v1/sessions", "api_token": f"/api/v1/maps?token={TOKEN}",
        "api_session": f"/api/v1/sessions/ses-1?token={TOKEN}",
        "api_session_up": f"/api/v1/sessions/..%2F..%2Fetc?token={TOKEN}",
        "api_default": f"/api/v1/default?token={TOKEN}", "api_unknown": f"/api/v2/x?token={TOKEN}",
    }
    for name, target in targets.items():
        write("http_" + name, request(target))
    write("http_bearer", request("/api/v1/maps", headers=f"Authorization: Bearer {TOKEN}\r\n"))
    write("http_post", request("/api/v1/maps", "POST", "Content-Length: 2\r\n") + b"{}")
    # Found by the fuzzer: a path that is not UTF-8 made the API's JSON error a 500.
    write("http_api_not_utf8",
          b"GET /api/\x8a\xce/x?token=" + TOKEN.encode() + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    write("http_keepalive_two", request("/") + request("//etc/hostname"))
    write("http_upgrade", request("/ws", headers="Upgrade: websocket\r\nConnection: upgrade\r\n"
                                  "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                                  "Sec-WebSocket-Version: 13\r\n"))
    for name, msg in CONTROL.items():
        text = json.dumps(msg).encode()
        write("text_" + name, text)
        write("ws_" + name, frame(0x1, text))
    hello = json.dumps(CONTROL["hello"]).encode()
    write("ws_session", b"".join(frame(0x1, json.dumps(CONTROL[k]).encode())
                                 for k in ("hello", "subscribe_session", "ack")))
    write("ws_fragmented", frame(0x1, hello[:5], fin=False) + frame(0x0, hello[5:]))
    write("ws_ping_close", frame(0x9, b"hi") + frame(0x8, struct.pack(">H", 1000)))
    write("ws_binary", frame(0x2, b"\x01\x02\x03"))
    write("ws_unmasked", frame(0x1, hello, masked=False))
    write("ws_long_length", frame(0x1, b"x" * 300))
    write("text_not_json", b"{\"type\": ")
    write("text_deep", b"[" * 40 + b"]" * 40)


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    corpus = pathlib.Path(sys.argv[1])
    stream, viewer = Corpus(corpus / "sensor_stream"), Corpus(corpus / "viewer_requests")
    stream_seeds(corpus / "sensor_packets", stream)
    viewer_seeds(viewer)
    print(f"wrote {stream.count} seeds to {stream.path}, {viewer.count} to {viewer.path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
