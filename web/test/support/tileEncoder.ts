import { encodeSmallestThree } from "../../src/protocol/quaternion";
import { zstdRawFrame } from "./zstdRaw";

/** One full-precision Gaussian, as the C++ map holds it. */
export interface Gaussian {
  mean: [number, number, number];
  logScale: [number, number, number];
  quat: [number, number, number, number]; // w x y z
  rgb: [number, number, number]; // SH-0 colour, 0..1
  opacity: number; // 0..1 (sigmoid already applied)
  sh1?: number[]; // 9: k1 rgb, k2 rgb, k3 rgb
}

export interface TileSpec {
  key: [number, number, number];
  version: number;
  size: number;
  gaussians: Gaussian[];
  sh1: boolean;
}

const clamp = (x: number, lo: number, hi: number) => Math.min(hi, Math.max(lo, x));

/** The raw (decompressed) payload of a tile, PROTOCOL.md "0x01 tile", and its header ranges. */
export function encodePayload(spec: TileSpec): { raw: Uint8Array; lmin: number; lmax: number; c1: number } {
  const g = spec.gaussians;
  const n = g.length;
  const per = 17 + (spec.sh1 ? 9 : 0);
  const raw = new Uint8Array(n * per);
  const v = new DataView(raw.buffer);
  let lmin = Infinity, lmax = -Infinity, c1 = 0;
  for (const x of g) for (const l of x.logScale) { lmin = Math.min(lmin, l); lmax = Math.max(lmax, l); }
  if (n === 0) { lmin = 0; lmax = 0; }
  if (spec.sh1) for (const x of g) for (const c of x.sh1 ?? []) c1 = Math.max(c1, Math.abs(c));
  const s = spec.size;
  g.forEach((x, i) => {
    for (let a = 0; a < 3; a++) {
      const local = x.mean[a]! / s - spec.key[a]!;
      v.setUint16(6 * i + 2 * a, clamp(Math.round(local * 65535), 0, 65535), true);
      const ls = lmax > lmin ? (x.logScale[a]! - lmin) / (lmax - lmin) : 0;
      raw[6 * n + 3 * i + a] = clamp(Math.round(ls * 255), 0, 255);
    }
    v.setUint32(9 * n + 4 * i, encodeSmallestThree(...x.quat), true);
    const c = 13 * n + 4 * i;
    for (let a = 0; a < 3; a++) raw[c + a] = Math.round(clamp(x.rgb[a]!, 0, 1) * 255);
    raw[c + 3] = Math.round(clamp(x.opacity, 0, 1) * 255);
    if (spec.sh1) {
      for (let k = 0; k < 9; k++) v.setInt8(17 * n + 9 * i + k, c1 > 0 ? Math.round(((x.sh1?.[k] ?? 0) / c1) * 127) : 0);
    }
  });
  return { raw, lmin, lmax, c1 };
}

export function tileHeader(spec: TileSpec, count: number, lmin: number, lmax: number, c1: number): Uint8Array {
  const h = new Uint8Array(40);
  const v = new DataView(h.buffer);
  v.setUint8(0, 0x01);
  v.setUint8(1, spec.sh1 ? 1 : 0);
  spec.key.forEach((k, a) => v.setInt32(4 + 4 * a, k, true));
  v.setUint32(16, spec.version, true);
  v.setUint32(20, count, true);
  v.setFloat32(24, spec.size, true);
  v.setFloat32(28, lmin, true);
  v.setFloat32(32, lmax, true);
  v.setFloat32(36, c1, true);
  return h;
}

/** A whole tile frame: header + zstd frame of the payload. */
export function encodeTileFrame(spec: TileSpec): Uint8Array {
  const { raw, lmin, lmax, c1 } = encodePayload(spec);
  const z = zstdRawFrame(raw);
  const h = tileHeader(spec, spec.gaussians.length, lmin, lmax, c1);
  const out = new Uint8Array(h.byteLength + z.byteLength);
  out.set(h);
  out.set(z, h.byteLength);
  return out;
}
