import { describe, expect, it } from "vitest";
import { decodeSmallestThree, encodeSmallestThree } from "../src/protocol/quaternion";
import { quaternionAngle } from "./support/quaternionAngle";

function decode(code: number): [number, number, number, number] {
  const out = new Float32Array(4);
  decodeSmallestThree(code, out, 0);
  return [out[3]!, out[0]!, out[1]!, out[2]!]; // back to w x y z
}

describe("smallest-three quaternion", () => {
  it("reads the bit layout: index in bits 31-30, then the others in w x y z order", () => {
    // Largest = x (index 1); w from bits 29-20 = 1023 -> +1/√2, y from bits 19-10 = 0 -> -1/√2,
    // z from bits 9-0 = 0 -> -1/√2 ... but that is not unit; use z = 511.5 ≈ 0 instead.
    const code = ((1 << 30) | (1023 << 20) | (0 << 10) | 512) >>> 0;
    const [w, x, y, z] = decode(code);
    expect(w).toBeCloseTo(Math.SQRT1_2, 6);
    expect(y).toBeCloseTo(-Math.SQRT1_2, 6);
    expect(z).toBeCloseTo((512 / 1023 * 2 - 1) / Math.SQRT2, 6);
    // 1 - w² - y² - z² is slightly negative: clamped to 0 rather than NaN.
    expect(x).toBe(0);
  });

  it("decodes identity with index 0 and the other three at mid-scale", () => {
    const code = ((0 << 30) | (512 << 20) | (512 << 10) | 512) >>> 0;
    const [w, x, y, z] = decode(code);
    expect(w).toBeCloseTo(1, 5);
    for (const v of [x, y, z]) expect(Math.abs(v)).toBeLessThan(1e-3);
  });

  it("puts the largest component at each of the four positions", () => {
    for (let i = 0; i < 4; i++) {
      const q = [0.1, 0.2, -0.3, 0.15];
      q[i] = -0.9; // negative largest: the encoder flips the sign of the whole quaternion
      const code = encodeSmallestThree(q[0]!, q[1]!, q[2]!, q[3]!);
      expect(code >>> 30).toBe(i);
      const d = decode(code);
      const n = Math.hypot(...q);
      for (let a = 0; a < 4; a++) expect(d[a]!).toBeCloseTo(-q[a]! / n, 2);
    }
  });

  it("round-trips random rotations within the 10-bit step", () => {
    let seed = 7;
    const rand = () => ((seed = (seed * 16807) % 2147483647) / 2147483647) * 2 - 1;
    let worst = 0;
    for (let k = 0; k < 2000; k++) {
      const q = [rand(), rand(), rand(), rand()];
      const d = decode(encodeSmallestThree(q[0]!, q[1]!, q[2]!, q[3]!));
      worst = Math.max(worst, quaternionAngle(q, d));
    }
    expect(worst).toBeLessThan(0.005); // radians; 10 bits over ±1/√2
  });
});
