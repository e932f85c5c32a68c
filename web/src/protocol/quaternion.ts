/**
 * Smallest-three quaternion code of the tile payload (PROTOCOL.md, "rotation"): bits 31-30
 * the index of the largest-magnitude component of (w, x, y, z), made positive; then the
 * other three, 10 bits each, in (w, x, y, z) order.
 */
const INV_SQRT2 = Math.SQRT1_2;

/** Writes the unit quaternion as x, y, z, w (three.js order) into out[offset..offset+3]. */
export function decodeSmallestThree(code: number, out: Float32Array, offset: number): void {
  const largest = code >>> 30;
  const a = (((code >>> 20) & 0x3ff) / 1023) * 2 - 1;
  const b = (((code >>> 10) & 0x3ff) / 1023) * 2 - 1;
  const c = ((code & 0x3ff) / 1023) * 2 - 1;
  const va = a * INV_SQRT2;
  const vb = b * INV_SQRT2;
  const vc = c * INV_SQRT2;
  // Quantization can push the sum past 1 by a hair; clamp instead of producing NaN.
  const big = Math.sqrt(Math.max(0, 1 - va * va - vb * vb - vc * vc));
  let w: number, x: number, y: number, z: number;
  switch (largest) {
    case 0: w = big; x = va; y = vb; z = vc; break;
    case 1: w = va; x = big; y = vb; z = vc; break;
    case 2: w = va; x = vb; y = big; z = vc; break;
    default: w = va; x = vb; y = vc; z = big; break;
  }
  out[offset] = x;
  out[offset + 1] = y;
  out[offset + 2] = z;
  out[offset + 3] = w;
}

/** The inverse, used by the tests and the mock server: (w, x, y, z) in, u32 code out. */
export function encodeSmallestThree(w: number, x: number, y: number, z: number): number {
  const q = [w, x, y, z];
  const n = Math.hypot(w, x, y, z);
  let largest = 0;
  for (let i = 1; i < 4; i++) if (Math.abs(q[i]!) > Math.abs(q[largest]!)) largest = i;
  const sign = q[largest]! < 0 ? -1 : 1;
  let code = largest << 30;
  let shift = 20;
  for (let i = 0; i < 4; i++) {
    if (i === largest) continue;
    const v = (sign * q[i]!) / n;
    const u = Math.round(((v / INV_SQRT2 + 1) / 2) * 1023);
    code |= Math.min(1023, Math.max(0, u)) << shift;
    shift -= 10;
  }
  return code >>> 0;
}
