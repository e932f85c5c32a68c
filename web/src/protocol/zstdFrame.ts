import { Decompress } from "fzstd";
import { ProtocolError } from "./errors";

const ZSTD_MAGIC = 0xfd2fb528;

/**
 * The Frame_Content_Size of a zstd frame header (RFC 8878 §3.1.1.1), or null when the
 * frame does not declare it. Read before decompressing so that a tile whose frame claims
 * a size other than the header's N·bytes is refused without allocating that size.
 */
export function zstdContentSize(data: Uint8Array): number | null {
  if (data.byteLength < 5) throw new ProtocolError("bad_payload", `zstd frame of ${data.byteLength} bytes`);
  const v = new DataView(data.buffer, data.byteOffset, data.byteLength);
  if (v.getUint32(0, true) !== ZSTD_MAGIC) throw new ProtocolError("bad_payload", "tile payload is not a zstd frame");
  const fhd = v.getUint8(4);
  const fcsFlag = fhd >>> 6;
  const singleSegment = (fhd >>> 5) & 1;
  const dictFlag = fhd & 3;
  const fcsBytes = [singleSegment ? 1 : 0, 2, 4, 8][fcsFlag]!;
  if (fcsBytes === 0) return null;
  const at = 5 + (singleSegment ? 0 : 1) + [0, 1, 2, 4][dictFlag]!;
  if (data.byteLength < at + fcsBytes) throw new ProtocolError("bad_payload", "truncated zstd frame header");
  switch (fcsBytes) {
    case 1: return v.getUint8(at);
    case 2: return v.getUint16(at, true) + 256;
    case 4: return v.getUint32(at, true);
    default: return v.getUint32(at, true) + v.getUint32(at + 4, true) * 2 ** 32;
  }
}

/**
 * Decompresses one tile payload into exactly `expected` bytes, or throws. fzstd's one-shot
 * decompress() trusts the declared content size and zero-fills a short frame, so the
 * streaming decoder is used to count what the blocks really hold; it also stops a frame
 * that would inflate past the size the tile header implies.
 */
export function decompressExact(data: Uint8Array, expected: number): Uint8Array {
  const declared = zstdContentSize(data);
  if (declared !== null && declared !== expected) {
    throw new ProtocolError("size_mismatch", `zstd frame declares ${declared} bytes, header implies ${expected}`);
  }
  const out = new Uint8Array(expected);
  let at = 0;
  let overflow = false;
  const stream = new Decompress((chunk) => {
    if (overflow || at + chunk.byteLength > expected) {
      overflow = true;
      return;
    }
    out.set(chunk, at);
    at += chunk.byteLength;
  });
  try {
    stream.push(data, true);
  } catch (e) {
    throw new ProtocolError("bad_payload", `zstd: ${e instanceof Error ? e.message : String(e)}`);
  }
  if (overflow) throw new ProtocolError("size_mismatch", `zstd frame holds more than the ${expected} bytes the header implies`);
  if (at !== expected) throw new ProtocolError("size_mismatch", `zstd frame holds ${at} bytes, header implies ${expected}`);
  return out;
}
