import { describe, expect, it } from "vitest";
import { ProtocolError } from "../src/protocol/errors";
import { parseTrajectory } from "../src/protocol/trajectory";

function frame(k: number, current: boolean, camera: boolean, values?: number[]): Uint8Array {
  const n = 8 + 28 * k + (current ? 28 : 0) + (camera ? 16 : 0);
  const b = new Uint8Array(n);
  const v = new DataView(b.buffer);
  v.setUint8(0, 2);
  v.setUint8(1, (current ? 1 : 0) | (camera ? 2 : 0));
  v.setUint32(4, k, true);
  const vals = values ?? Array.from({ length: (n - 8) / 4 }, (_, i) => i + 1);
  vals.forEach((x, i) => v.setFloat32(8 + 4 * i, x, true));
  return b;
}

const faultOf = (f: () => unknown) => {
  try { f(); } catch (e) { return e instanceof ProtocolError ? e.fault : "other"; }
  return "none";
};

describe("trajectory frame", () => {
  it("reads keyframes, the current pose and the camera model in order", () => {
    const t = parseTrajectory(frame(2, true, true));
    expect(t.keyframes).toEqual([{ t: [1, 2, 3], q: [4, 5, 6, 7] }, { t: [8, 9, 10], q: [11, 12, 13, 14] }]);
    expect(t.current).toEqual({ t: [15, 16, 17], q: [18, 19, 20, 21] });
    expect(t.camera).toEqual({ width: 22, height: 23, fx: 24, fy: 25 });
  });

  it("takes the camera model right after the keyframes when there is no current pose", () => {
    const t = parseTrajectory(frame(1, false, true));
    expect(t.current).toBeNull();
    expect(t.camera).toEqual({ width: 8, height: 9, fx: 10, fy: 11 });
  });

  it("refuses wrong lengths, opcodes and non-finite values", () => {
    expect(faultOf(() => parseTrajectory(frame(2, true, false).subarray(0, 70)))).toBe("size_mismatch");
    expect(faultOf(() => parseTrajectory(new Uint8Array([2, 0, 0])))).toBe("short_frame");
    const op = frame(0, false, false); op[0] = 3;
    expect(faultOf(() => parseTrajectory(op))).toBe("bad_opcode");
    const big = frame(0, false, false); new DataView(big.buffer).setUint32(4, 0xffffffff, true);
    expect(faultOf(() => parseTrajectory(big))).toBe("size_mismatch");
    expect(faultOf(() => parseTrajectory(frame(1, false, false, [0, 0, NaN, 0, 0, 0, 1])))).toBe("bad_payload");
    expect(faultOf(() => parseTrajectory(frame(0, false, true, [640, 0, 500, 500])))).toBe("bad_payload");
  });
});
