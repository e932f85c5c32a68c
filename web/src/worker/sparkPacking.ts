import type { DecodedTile } from "../protocol/tile";

/**
 * Spark's PackedSplats layout (@sparkjsdev/spark 2.2.0, utils.setPackedSplat and
 * encodeSh1Rgb), written here so the worker packs tiles without loading Spark: 4 u32 per
 * splat (RGBA8; centre x, y, z as float16; octahedral axis + angle quaternion; 8-bit log
 * scales) and 2 u32 of 7-bit SH-1. test/sparkPacking.test.ts checks it word for word
 * against Spark's own functions, so a Spark upgrade that changes the layout fails there.
 * Tiles are drawn in chunks of CHUNK_TILES³ tiles, one SplatMesh per chunk (hundreds of
 * meshes, one per tile of a LiDAR map, make Spark's per-mesh passes the bottleneck), so
 * every tile uses Spark's default encoding ranges and its centres are packed relative to
 * its chunk's centre: float16 world coordinates would lose centimetres far from the world
 * origin, chunk-local ones keep ±CHUNK_TILES·s/2 (16 m: under 8 mm steps).
 */
export const CHUNK_TILES = 4;
export interface SplatEncoding {
  rgbMin: number;
  rgbMax: number;
  lnScaleMin: number;
  lnScaleMax: number;
  sh1Max: number;
}

export interface PackedTile {
  chunk: string; // "cx,cy,cz"
  kx: number;
  ky: number;
  kz: number;
  version: number;
  count: number;
  origin: [number, number, number];
  packed: Uint32Array; // 4 per splat
  sh1: Uint32Array | null; // 2 per splat
  encoding: SplatEncoding;
  boxMin: [number, number, number];
  boxMax: [number, number, number];
}

const SPLAT_TEX_WIDTH = 2048;
const SPLAT_TEX_HEIGHT = 2048;
const SCALE_ZERO = Math.exp(-30);

/** Spark's computeMaxSplats: capacity rounded to whole texture rows/layers. */
export function sparkCapacity(n: number): number {
  const height = Math.max(1, Math.min(SPLAT_TEX_HEIGHT, Math.ceil(n / SPLAT_TEX_WIDTH)));
  const depth = Math.ceil(n / (SPLAT_TEX_WIDTH * height));
  return SPLAT_TEX_WIDTH * height * depth;
}

const f32 = new Float32Array(1);
const u32 = new Uint32Array(f32.buffer);
type F16Ctor = new (n: number) => { [i: number]: number; buffer: ArrayBuffer };
const F16 = (globalThis as { Float16Array?: F16Ctor }).Float16Array;
const f16 = F16 ? new F16(1) : null;
const u16 = f16 ? new Uint16Array(f16.buffer) : null;

/** float32 → float16 bits, as Spark's toHalf (native Float16Array when there is one). */
export function toHalf(f: number): number {
  if (f16 && u16) {
    f16[0] = f;
    return u16[0]!;
  }
  f32[0] = f;
  const bits = u32[0]!;
  const sign = ((bits >> 31) & 1) << 15;
  const exp = (bits >> 23) & 255;
  const frac = bits & 8388607;
  if (exp === 255) return frac !== 0 ? sign | 32767 : sign | 31744;
  const e = exp - 127 + 15;
  if (e >= 31) return sign | 31744;
  if (e <= 0) {
    if (e < -10) return sign;
    return sign | ((frac | 8388608) >> (1 - e + 13));
  }
  return sign | (e << 10) | (frac >> 13);
}

const u8 = (v: number) => Math.max(0, Math.min(255, Math.round(v * 255)));

/** Spark's encodeQuatOctXy88R8 for the unit quaternion (x, y, z, w). */
export function encodeQuatOct888(x: number, y: number, z: number, w: number): number {
  const n = Math.hypot(x, y, z, w) || 1;
  x /= n; y /= n; z /= n; w /= n;
  if (w < 0) { x = -x; y = -y; z = -z; w = -w; }
  const theta = 2 * Math.acos(w);
  const xyz = Math.sqrt(x * x + y * y + z * z);
  let ax = 1, ay = 0, az = 0;
  if (xyz >= 1e-6) { ax = x / xyz; ay = y / xyz; az = z / xyz; }
  const sum = Math.abs(ax) + Math.abs(ay) + Math.abs(az);
  let px = ax / sum, py = ay / sum;
  if (az < 0) {
    const t = px;
    px = (1 - Math.abs(py)) * (px >= 0 ? 1 : -1);
    py = (1 - Math.abs(t)) * (py >= 0 ? 1 : -1);
  }
  const qu = Math.round((px * 0.5 + 0.5) * 255);
  const qv = Math.round((py * 0.5 + 0.5) * 255);
  const angle = Math.round(theta * (255 / Math.PI));
  return (angle << 16) | (qv << 8) | qu;
}

function scaleCode(s: number, lnMin: number, k: number): number {
  if (s < SCALE_ZERO) return 0;
  return Math.min(255, Math.max(1, Math.round((Math.log(s) - lnMin) * k) + 1));
}

/** Spark's DEFAULT_SPLAT_ENCODING: one encoding for all tiles, so chunks concatenate. */
export const SPARK_ENCODING: SplatEncoding = { rgbMin: 0, rgbMax: 1, lnScaleMin: -12, lnScaleMax: 9, sh1Max: 1 };

export function chunkOf(t: { kx: number; ky: number; kz: number; size: number }): { key: string; origin: [number, number, number] } {
  const c = [t.kx, t.ky, t.kz].map((k) => Math.floor(k / CHUNK_TILES));
  const o = c.map((ci) => (ci * CHUNK_TILES + CHUNK_TILES / 2) * t.size) as [number, number, number];
  return { key: c.join(","), origin: o };
}

export function packTile(t: DecodedTile): PackedTile {
  const n = t.count;
  const packed = new Uint32Array(n * 4); // unpadded: chunks concatenate and pad (sparkCapacity)
  const enc = SPARK_ENCODING;
  const { key: chunk, origin } = chunkOf(t);
  const k = 254 / (enc.lnScaleMax - enc.lnScaleMin);
  const { centers: c, scales: s, quaternions: q, rgba } = t;
  const lo: [number, number, number] = [Infinity, Infinity, Infinity];
  const hi: [number, number, number] = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) {
    const i3 = 3 * i, i4 = 4 * i;
    for (let a = 0; a < 3; a++) {
      const v = c[i3 + a]!;
      if (v < lo[a]!) lo[a] = v;
      if (v > hi[a]!) hi[a] = v;
    }
    const oct = encodeQuatOct888(q[i4]!, q[i4 + 1]!, q[i4 + 2]!, q[i4 + 3]!);
    // RGBA bytes go through Spark's float path (/255 then ×255, rounded): the same bytes.
    packed[i4] = (rgba[i4]! | (rgba[i4 + 1]! << 8) | (rgba[i4 + 2]! << 16) | (rgba[i4 + 3]! << 24)) >>> 0;
    packed[i4 + 1] = (toHalf(c[i3]! - origin[0]) | (toHalf(c[i3 + 1]! - origin[1]) << 16)) >>> 0;
    packed[i4 + 2] = (toHalf(c[i3 + 2]! - origin[2]) | ((oct & 255) << 16) | (((oct >>> 8) & 255) << 24)) >>> 0;
    packed[i4 + 3] = (scaleCode(s[i3]!, enc.lnScaleMin, k) | (scaleCode(s[i3 + 1]!, enc.lnScaleMin, k) << 8) |
      (scaleCode(s[i3 + 2]!, enc.lnScaleMin, k) << 16) | (((oct >>> 16) & 255) << 24)) >>> 0;
  }
  let sh1: Uint32Array | null = null;
  if (t.sh1) {
    sh1 = new Uint32Array(n * 2);
    const scale = 63 / enc.sh1Max;
    for (let i = 0; i < n; i++) {
      for (let j = 0; j < 9; j++) {
        const v = Math.round(Math.max(-63, Math.min(63, t.sh1[9 * i + j]! * scale))) & 127;
        const bit = j * 7;
        const word = bit >>> 5;
        const off = bit - word * 32;
        sh1[2 * i + word] = (sh1[2 * i + word]! | (v << off)) >>> 0;
        if (off + 7 > 32) sh1[2 * i + word + 1] = (sh1[2 * i + word + 1]! | (v >>> (32 - off))) >>> 0;
      }
    }
  }
  if (n === 0) { lo.fill(0); hi.fill(0); }
  return { chunk, kx: t.kx, ky: t.ky, kz: t.kz, version: t.version, count: n, origin, packed, sh1, encoding: enc, boxMin: lo, boxMax: hi };
}

export function packedTransferables(p: PackedTile): ArrayBuffer[] {
  const list = [p.packed.buffer as ArrayBuffer];
  if (p.sh1) list.push(p.sh1.buffer as ArrayBuffer);
  return list;
}
