import type { ProtocolFault } from "../protocol/errors";
import type { PackedTile } from "./sparkPacking";

/** Main thread → decoder worker: one tile frame, its buffer transferred. */
export interface DecodeRequest {
  id: number;
  frame: ArrayBuffer;
}

/** Decoder worker → main thread: the tile in Spark's layout, its buffers transferred. */
export type DecodeReply =
  | { id: number; ok: true; tile: PackedTile; decodeMs: number }
  | { id: number; ok: false; fault: ProtocolFault; message: string };
