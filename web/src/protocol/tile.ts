import { ProtocolError } from "./errors";
import { OP_TILE } from "./opcodes";
import { decodeSmallestThree } from "./quaternion";

/** Tile frame header (PROTOCOL.md, "0x01 tile"). */
export const TILE_HEADER_BYTES = 40;
const BASE_BYTES_PER_GAUSSIAN = 17;
const SH1_BYTES_PER_GAUSSIAN = 9;
/** Far above any real tile (an 8 m cube); refuses a header that would allocate gigabytes. */
export const MAX_TILE_GAUSSIANS = 4_000_000;

export interface TileKey {
  kx: number;
  ky: number;
  kz: number;
}

export interface TileHeader extends TileKey {
  hasSh1: boolean;
  version: number;
  count: number;
  size: number;
  lmin: number;
  lmax: number;
  c1: number;
}

/** A decoded tile, structure of arrays, ready to pack into Spark's splat layout. */
export interface DecodedTile extends TileHeader {
  centers: Float32Array; // 3N, metres, world frame
  scales: Float32Array; // 3N, metres (exp of the log scale)
  quaternions: Float32Array; // 4N, x y z w
  rgba: Uint8Array; // 4N, opacity in A
  sh1: Float32Array | null; // 9N, k1 rgb, k2 rgb, k3 rgb
}

export function tileKeyString(k: TileKey): string {
  return `${k.kx},${k.ky},${k.kz}`;
}

export function payloadBytes(count: number, hasSh1: boolean): number {
  return count * (BASE_BYTES_PER_GAUSSIAN + (hasSh1 ? SH1_BYTES_PER_GAUSSIAN : 0));
}

export function parseTileHeader(frame: Uint8Array): TileHeader {
  if (frame.byteLength < TILE_HEADER_BYTES) {
    throw new ProtocolError("short_frame", `tile frame of ${frame.byteLength} bytes < header ${TILE_HEADER_BYTES}`);
  }
  const v = new DataView(frame.buffer, frame.byteOffset, frame.byteLength);
  if (v.getUint8(0) !== OP_TILE) {
    throw new ProtocolError("bad_opcode", `tile frame with opcode ${v.getUint8(0)}`);
  }
  const header: TileHeader = {
    hasSh1: (v.getUint8(1) & 1) !== 0,
    kx: v.getInt32(4, true),
    ky: v.getInt32(8, true),
    kz: v.getInt32(12, true),
    version: v.getUint32(16, true),
    count: v.getUint32(20, true),
    size: v.getFloat32(24, true),
    lmin: v.getFloat32(28, true),
    lmax: v.getFloat32(32, true),
    c1: v.getFloat32(36, true),
  };
  const key = tileKeyString(header);
  if (!(Number.isFinite(header.size) && header.size > 0)) {
    throw new ProtocolError("bad_header", `tile ${key}: size ${header.size}`);
  }
  if (!(Number.isFinite(header.lmin) && Number.isFinite(header.lmax) && header.lmin <= header.lmax)) {
    throw new ProtocolError("bad_header", `tile ${key}: log-scale range [${header.lmin}, ${header.lmax}]`);
  }
  if (!(Number.isFinite(header.c1) && header.c1 >= 0)) {
    throw new ProtocolError("bad_header", `tile ${key}: SH-1 scale ${header.c1}`);
  }
  if (header.count > MAX_TILE_GAUSSIANS) {
    throw new ProtocolError("bad_header", `tile ${key}: count ${header.count} > ${MAX_TILE_GAUSSIANS}`);
  }
  return header;
}

/** Decodes the decompressed payload; `raw` must be exactly payloadBytes(count, hasSh1). */
export function decodeTilePayload(header: TileHeader, raw: Uint8Array): DecodedTile {
  const n = header.count;
  const expected = payloadBytes(n, header.hasSh1);
  if (raw.byteLength !== expected) {
    throw new ProtocolError(
      "size_mismatch",
      `tile ${tileKeyString(header)}: payload ${raw.byteLength} bytes, expected ${expected} for ${n} Gaussians`,
    );
  }
  const v = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
  const centers = new Float32Array(3 * n);
  const scales = new Float32Array(3 * n);
  const quaternions = new Float32Array(4 * n);
  const s = header.size;
  const step = s / 65535;
  const ox = header.kx * s, oy = header.ky * s, oz = header.kz * s;
  for (let i = 0; i < n; i++) {
    const o = 6 * i;
    centers[3 * i] = ox + v.getUint16(o, true) * step;
    centers[3 * i + 1] = oy + v.getUint16(o + 2, true) * step;
    centers[3 * i + 2] = oz + v.getUint16(o + 4, true) * step;
  }
  const scaleBase = 6 * n;
  const lrange = (header.lmax - header.lmin) / 255;
  for (let j = 0; j < 3 * n; j++) {
    scales[j] = Math.exp(header.lmin + raw[scaleBase + j]! * lrange);
  }
  const rotBase = 9 * n;
  for (let i = 0; i < n; i++) {
    decodeSmallestThree(v.getUint32(rotBase + 4 * i, true), quaternions, 4 * i);
  }
  const colourBase = 13 * n;
  // slice, not subarray: the arrays are transferred out of the worker on their own buffers.
  const rgba = raw.slice(colourBase, colourBase + 4 * n);
  let sh1: Float32Array | null = null;
  if (header.hasSh1) {
    const shBase = 17 * n;
    sh1 = new Float32Array(9 * n);
    const k = header.c1 / 127;
    for (let j = 0; j < 9 * n; j++) sh1[j] = v.getInt8(shBase + j) * k;
  }
  return { ...header, centers, scales, quaternions, rgba, sh1 };
}

/** Header + decompression + payload: the whole tile frame. */
export function decodeTileFrame(frame: Uint8Array, decompress: (data: Uint8Array, expected: number) => Uint8Array): DecodedTile {
  const header = parseTileHeader(frame);
  const body = frame.subarray(TILE_HEADER_BYTES);
  const expected = payloadBytes(header.count, header.hasSh1);
  // A removal (count 0) may come with an empty zstd frame or with none at all.
  const raw = header.count === 0 && body.byteLength === 0 ? new Uint8Array(0) : decompress(body, expected);
  return decodeTilePayload(header, raw);
}
