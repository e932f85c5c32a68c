/// <reference lib="webworker" />
// Decodes tile frames off the main thread: zstd (fzstd), dequantization and packing into
// Spark's splat layout of up to millions of Gaussians would otherwise stall rendering.
import { ProtocolError } from "../protocol/errors";
import { decodeTileFrame } from "../protocol/tile";
import { decompressExact } from "../protocol/zstdFrame";
import type { DecodeReply, DecodeRequest } from "./messages";
import { packTile, packedTransferables } from "./sparkPacking";

const scope = self as unknown as DedicatedWorkerGlobalScope;

scope.onmessage = (event: MessageEvent<DecodeRequest>) => {
  const { id, frame } = event.data;
  const start = performance.now();
  let reply: DecodeReply;
  try {
    const tile = packTile(decodeTileFrame(new Uint8Array(frame), decompressExact));
    reply = { id, ok: true, tile, decodeMs: performance.now() - start };
    scope.postMessage(reply, packedTransferables(tile));
    return;
  } catch (e) {
    if (e instanceof ProtocolError) reply = { id, ok: false, fault: e.fault, message: e.message };
    else reply = { id, ok: false, fault: "bad_payload", message: e instanceof Error ? e.message : String(e) };
  }
  scope.postMessage(reply);
};
