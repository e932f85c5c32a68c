import { describe, expect, it } from "vitest";
import { ProtocolError } from "../src/protocol/errors";
import { decodeTileFrame, parseTileHeader, payloadBytes } from "../src/protocol/tile";
import { decompressExact as unzstd } from "../src/protocol/zstdFrame";
import { encodeTileFrame, tileHeader, type Gaussian } from "./support/tileEncoder";
import { zstdRawFrame } from "./support/zstdRaw";


function fault(f: () => unknown): string {
  try {
    f();
  } catch (e) {
    if (e instanceof ProtocolError) return e.fault;
    throw e;
  }
  return "none";
}

function concat(...parts: Uint8Array[]): Uint8Array {
  const out = new Uint8Array(parts.reduce((n, p) => n + p.byteLength, 0));
  let at = 0;
  for (const p of parts) { out.set(p, at); at += p.byteLength; }
  return out;
}

describe("tile frame, hand-built bytes", () => {
  // Two Gaussians in tile (1, -1, 0) of 8 m, every field written byte by byte.
  const n = 2;
  const raw = new Uint8Array(n * 26);
  const v = new DataView(raw.buffer);
  v.setUint16(0, 0, true); v.setUint16(2, 65535, true); v.setUint16(4, 32768, true); // g0 position
  v.setUint16(6, 65535, true); v.setUint16(8, 0, true); v.setUint16(10, 1, true); // g1 position
  raw.set([0, 255, 128, 51, 51, 51], 12); // log scales
  v.setUint32(18, ((0 << 30) | (512 << 20) | (512 << 10) | 512) >>> 0, true); // g0 ≈ identity
  v.setUint32(22, ((3 << 30) | (512 << 20) | (512 << 10) | 512) >>> 0, true); // g1 ≈ z-axis 180°
  raw.set([255, 0, 10, 128, 1, 2, 3, 255], 26); // RGBA
  const sh = new Int8Array(raw.buffer, 34, 18);
  sh.set([127, -127, 0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -5, -6, -7, -8, -9]);
  const header = new Uint8Array(40);
  const h = new DataView(header.buffer);
  h.setUint8(0, 1); h.setUint8(1, 1);
  h.setInt32(4, 1, true); h.setInt32(8, -1, true); h.setInt32(12, 0, true);
  h.setUint32(16, 42, true); h.setUint32(20, n, true);
  h.setFloat32(24, 8, true); h.setFloat32(28, -5, true); h.setFloat32(32, 0, true); h.setFloat32(36, 0.5, true);
  const frame = concat(header, zstdRawFrame(raw));

  it("decodes positions, scales, rotations, colours and SH 1 as PROTOCOL.md says", () => {
    const t = decodeTileFrame(frame, unzstd);
    expect([t.kx, t.ky, t.kz, t.version, t.count, t.hasSh1]).toEqual([1, -1, 0, 42, 2, true]);
    const c = [...t.centers];
    const close = (a: number[], b: number[], eps: number) => a.forEach((x, i) => expect(x).toBeCloseTo(b[i]!, eps));
    close(c.slice(0, 3), [8, 0, (32768 / 65535) * 8], 5);
    close(c.slice(3, 6), [16, -8, (1 / 65535) * 8], 5);
    close([...t.scales], [Math.exp(-5), Math.exp(0), Math.exp(-5 + (128 / 255) * 5), Math.exp(-4), Math.exp(-4), Math.exp(-4)], 5);
    expect(t.quaternions[3]).toBeCloseTo(1, 5); // g0 w
    expect(t.quaternions[4 + 2]).toBeCloseTo(1, 5); // g1 z
    expect([...t.rgba]).toEqual([255, 0, 10, 128, 1, 2, 3, 255]);
    expect(t.sh1![0]).toBeCloseTo(0.5, 6);
    expect(t.sh1![1]).toBeCloseTo(-0.5, 6);
    expect(t.sh1![17]).toBeCloseTo((-9 / 127) * 0.5, 6);
  });

  it("refuses a bad opcode, a short frame, a wrong payload size and a bad header", () => {
    const bad = frame.slice(); bad[0] = 2;
    expect(fault(() => decodeTileFrame(bad, unzstd))).toBe("bad_opcode");
    expect(fault(() => decodeTileFrame(frame.subarray(0, 39), unzstd))).toBe("short_frame");
    // Header says 3 Gaussians, payload holds 2 (frame content size says 52, header implies 78).
    const more = frame.slice(); new DataView(more.buffer).setUint32(20, 3, true);
    expect(fault(() => decodeTileFrame(more, unzstd))).toBe("size_mismatch");
    // A frame declaring the right size whose blocks hold less, or more, is caught too.
    const short = concat(header, zstdRawFrame(raw.subarray(0, 50), 52));
    expect(fault(() => decodeTileFrame(short, unzstd))).toBe("size_mismatch");
    const long = concat(header, zstdRawFrame(concat(raw, new Uint8Array(9)), 52));
    expect(fault(() => decodeTileFrame(long, unzstd))).not.toBe("none");
    const notZstd = concat(header, new Uint8Array(20));
    expect(fault(() => decodeTileFrame(notZstd, unzstd))).toBe("bad_payload");
    const lmin = frame.slice(); new DataView(lmin.buffer).setFloat32(28, 1, true);
    expect(fault(() => parseTileHeader(lmin))).toBe("bad_header");
    const size = frame.slice(); new DataView(size.buffer).setFloat32(24, 0, true);
    expect(fault(() => parseTileHeader(size))).toBe("bad_header");
    const nan = frame.slice(); new DataView(nan.buffer).setFloat32(36, NaN, true);
    expect(fault(() => parseTileHeader(nan))).toBe("bad_header");
    const huge = frame.slice(); new DataView(huge.buffer).setUint32(20, 0xffffffff, true);
    expect(fault(() => parseTileHeader(huge))).toBe("bad_header");
  });

  it("accepts a removal (count 0) with or without an empty zstd frame", () => {
    const empty = header.slice(); new DataView(empty.buffer).setUint32(20, 0, true);
    expect(decodeTileFrame(empty, unzstd).count).toBe(0);
    expect(decodeTileFrame(concat(empty, zstdRawFrame(new Uint8Array(0))), unzstd).count).toBe(0);
  });
});

describe("tile frame, TS encoder round trip", () => {
  it("stays within the quantization steps for many Gaussians over several zstd blocks", () => {
    let seed = 3;
    const r = () => (seed = (seed * 48271) % 2147483647) / 2147483647;
    const gaussians: Gaussian[] = [];
    for (let i = 0; i < 9000; i++) { // 9000 · 26 B > 128 KiB: several raw blocks
      gaussians.push({
        mean: [-16 + r() * 8, 8 + r() * 8, r() * 8],
        logScale: [-6 + r() * 4, -6 + r() * 4, -6 + r() * 4],
        quat: [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5],
        rgb: [r(), r(), r()],
        opacity: r(),
        sh1: Array.from({ length: 9 }, () => r() - 0.5),
      });
    }
    const frame = encodeTileFrame({ key: [-2, 1, 0], version: 7, size: 8, gaussians, sh1: true });
    const t = decodeTileFrame(frame, unzstd);
    expect(t.count).toBe(9000);
    expect(payloadBytes(t.count, true)).toBe(9000 * 26);
    let posErr = 0, logErr = 0, colErr = 0, shErr = 0;
    gaussians.forEach((g, i) => {
      for (let a = 0; a < 3; a++) {
        posErr = Math.max(posErr, Math.abs(t.centers[3 * i + a]! - g.mean[a]!));
        logErr = Math.max(logErr, Math.abs(Math.log(t.scales[3 * i + a]!) - g.logScale[a]!));
        colErr = Math.max(colErr, Math.abs(t.rgba[4 * i + a]! / 255 - g.rgb[a]!));
      }
      for (let k = 0; k < 9; k++) shErr = Math.max(shErr, Math.abs(t.sh1![9 * i + k]! - g.sh1![k]!));
    });
    expect(posErr).toBeLessThan(1e-3); // the bound: 1 mm in 8 m tiles
    expect(logErr).toBeLessThan(4 / 255);
    expect(colErr).toBeLessThanOrEqual(0.5 / 255 + 1e-9);
    expect(shErr).toBeLessThan(0.5 / 127 + 1e-6);
  });

  it("writes a header the parser reads back", () => {
    const h = tileHeader({ key: [3, -4, 5], version: 9, size: 4, gaussians: [], sh1: false }, 0, 0, 0, 0);
    const p = parseTileHeader(h);
    expect([p.kx, p.ky, p.kz, p.version, p.count, p.size, p.hasSh1]).toEqual([3, -4, 5, 9, 0, 4, false]);
  });
});
