import { setPackedSplat, utils } from "@sparkjsdev/spark";
import { describe, expect, it } from "vitest";
import type { DecodedTile } from "../src/protocol/tile";
import { packTile, sparkCapacity, toHalf } from "../src/worker/sparkPacking";

function randomTile(n: number, sh: boolean): DecodedTile {
  let seed = 11;
  const r = () => (seed = (seed * 48271) % 2147483647) / 2147483647;
  const t: DecodedTile = {
    kx: -1, ky: 2, kz: 0, version: 5, count: n, hasSh1: sh, size: 8, lmin: -6, lmax: -1, c1: 0.4,
    centers: new Float32Array(3 * n), scales: new Float32Array(3 * n), quaternions: new Float32Array(4 * n),
    rgba: new Uint8Array(4 * n), sh1: sh ? new Float32Array(9 * n) : null,
  };
  for (let i = 0; i < n; i++) {
    t.centers.set([-8 + 8 * r(), 16 + 8 * r(), 8 * r()], 3 * i);
    t.scales.set([Math.exp(-6 + 5 * r()), Math.exp(-6 + 5 * r()), Math.exp(-6 + 5 * r())], 3 * i);
    const q = [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5];
    const m = Math.hypot(...q);
    t.quaternions.set(q.map((v) => v / m), 4 * i);
    t.rgba.set([255 * r(), 255 * r(), 255 * r(), 255 * r()].map(Math.round), 4 * i);
    if (t.sh1) t.sh1.set(Array.from({ length: 9 }, () => (r() - 0.5) * 2.4), 9 * i); // past sh1Max: clamped
  }
  // Edge cases: identity rotation, w < 0, a zero-axis quaternion, opaque white.
  t.quaternions.set([0, 0, 0, 1], 0);
  t.quaternions.set([0.1, -0.2, 0.3, -0.927], 4);
  t.rgba.set([255, 255, 255, 255], 4);
  return t;
}

describe("Spark packing in the worker", () => {
  it("writes the same words as Spark's setPackedSplat and encodeSh1Rgb", () => {
    const t = randomTile(3000, true);
    const p = packTile(t);
    expect(p.packed.length).toBe(4 * 3000);
    for (const n of [1, 2048, 3000, 2048 * 2048 + 1]) expect(sparkCapacity(n)).toBe(utils.computeMaxSplats(n));
    const ref = new Uint32Array(p.packed.length);
    const refSh = new Uint32Array(p.sh1!.length);
    for (let i = 0; i < t.count; i++) {
      const c = t.centers, s = t.scales, q = t.quaternions, a = t.rgba;
      setPackedSplat(ref, i, c[3 * i]! - p.origin[0], c[3 * i + 1]! - p.origin[1], c[3 * i + 2]! - p.origin[2],
        s[3 * i]!, s[3 * i + 1]!, s[3 * i + 2]!, q[4 * i]!, q[4 * i + 1]!, q[4 * i + 2]!, q[4 * i + 3]!,
        a[4 * i + 3]! / 255, a[4 * i]! / 255, a[4 * i + 1]! / 255, a[4 * i + 2]! / 255, p.encoding);
      utils.encodeSh1Rgb(refSh, i, t.sh1!.subarray(9 * i, 9 * i + 9), p.encoding);
    }
    let mismatches = 0;
    for (let j = 0; j < ref.length; j++) if (ref[j] !== p.packed[j]) mismatches++;
    expect(mismatches).toBe(0);
    expect([...p.sh1!]).toEqual([...refSh]);
  });

  it("packs centres relative to the tile centre and bounds them", () => {
    const p = packTile(randomTile(10, false));
    // Tile (-1, 2, 0) of 8 m is in chunk (-1, 0, 0) of 4³ tiles, centred at (-16, 16, 16).
    expect(p.chunk).toBe("-1,0,0");
    expect(p.origin).toEqual([-16, 16, 16]);
    expect(p.sh1).toBeNull();
    for (let a = 0; a < 3; a++) expect(p.boxMin[a]).toBeLessThanOrEqual(p.boxMax[a]!);
    expect(toHalf(1)).toBe(0x3c00);
    expect(toHalf(-2)).toBe(0xc000);
  });
});
