#!/usr/bin/env python3
"""A gRPC client that is not ours: Python's grpcio with no generated code, sending the Slam
service raw bytes (server_foreign_clients.sh). Exits 1 with the first failure.
usage: foreign_grpc_client.py HOST:PORT TOKEN DATA_DIR WEB_ROOT
"""
import sys

import grpc

GARBAGE = b"\xff\xff\xff\xff\x0f\x01\x02"  # wire type 7: never parses
TRUNCATED = b"\x0a\x40short"  # a length that runs past the end


def field_bytes(number: int, payload: bytes) -> bytes:
    assert len(payload) < 128
    return bytes([number << 3 | 2, len(payload)]) + payload


def expect(call, code, contains, server_paths, what):
    try:
        call()
    except grpc.RpcError as e:
        message = e.details() or ""
        if e.code() != code or contains not in message:
            sys.exit(f"FAIL: {what}: {e.code()} '{message}', wanted {code} with '{contains}'")
        for p in server_paths:
            if p in message:
                sys.exit(f"FAIL: {what}: the message names the server path {p}: '{message}'")
        print(f"{what}: {e.code().name}: {message}")
        return
    sys.exit(f"FAIL: {what}: answered OK")


def main() -> int:
    addr, token, data_dir, web_root = sys.argv[1:5]
    channel = grpc.insecure_channel(addr)
    grpc.channel_ready_future(channel).result(timeout=10)
    md = (("authorization", f"Bearer {token}"),)
    paths = [data_dir, web_root, "rmgs.db"]

    def stream(messages):
        call = channel.stream_unary("/rmgs.v1.Slam/StreamSensors")
        return lambda: call(iter(messages), metadata=md, timeout=10)

    def unary(method, request):
        call = channel.unary_unary("/rmgs.v1.Slam/" + method)
        return lambda: call(request, metadata=md, timeout=10)

    def server_streaming(method, request):
        call = channel.unary_stream("/rmgs.v1.Slam/" + method)
        return lambda: list(call(request, metadata=md, timeout=10))

    invalid = grpc.StatusCode.INVALID_ARGUMENT
    expect(stream([]), invalid, "before its first message", paths, "StreamSensors, no message")
    expect(stream([GARBAGE]), invalid, "message 0 ", paths, "StreamSensors, garbage")
    expect(stream([TRUNCATED]), invalid, "message 0 ", paths, "StreamSensors, truncated")
    first = field_bytes(1, b"ses-999")  # parses: an unknown session
    expect(stream([first]), grpc.StatusCode.NOT_FOUND, "ses-999", paths, "StreamSensors, unknown")
    for method in ("CreateSession", "GetSession", "FinishSession", "ListMaps"):
        expect(unary(method, TRUNCATED), invalid, "does not parse", paths, method + ", truncated")
    for method in ("WatchSession", "ExportMap"):
        expect(server_streaming(method, GARBAGE), invalid, "does not parse", paths,
               method + ", garbage")
    # ExportMapRequest{map_id: "map-404", format: PLY}
    export_404 = field_bytes(1, b"map-404") + b"\x10\x01"
    expect(server_streaming("ExportMap", export_404), grpc.StatusCode.NOT_FOUND, "map-404",
           paths, "ExportMap, unknown map")
    # And without the token: refused before anything is parsed, garbage or not.
    for request in (b"", GARBAGE):
        call = channel.unary_unary("/rmgs.v1.Slam/ListMaps")
        expect(lambda: call(request, timeout=10), grpc.StatusCode.UNAUTHENTICATED, "", paths,
               "ListMaps, no token")
    call = channel.stream_unary("/rmgs.v1.Slam/StreamSensors")
    expect(lambda: call(iter([GARBAGE]), timeout=10), grpc.StatusCode.UNAUTHENTICATED, "",
           paths, "StreamSensors, no token")
    return 0


if __name__ == "__main__":
    sys.exit(main())
