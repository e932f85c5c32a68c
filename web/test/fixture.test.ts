// The JS decoder against tile frames written by the C++ encoder (web/test/FIXTURE.md).
// RMGS_VIEWER_FIXTURE_DIR names the folder; when it is set the files must be there (a
// missing fixture is a failure, not a skip), when unset the test is skipped with a note.
import { existsSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { describe, expect, it } from "vitest";
import { decodeTileFrame, parseTileHeader } from "../src/protocol/tile";
import { decompressExact } from "../src/protocol/zstdFrame";
import { quaternionAngle } from "./support/quaternionAngle";

const dir = process.env["RMGS_VIEWER_FIXTURE_DIR"];

interface Expected {
  protocol_version: number;
  tiles: Array<{
    file: string;
    bytes: number;
    header: { opcode: number; flags: number; key: [number, number, number]; version: number; count: number; tile_size_m: number; lmin: number; lmax: number; c1: number };
    decoded: { means: number[][]; log_scales: number[][]; scales: number[][]; rotations_wxyz: number[][]; rgba: number[][]; sh1?: number[][] };
    original: { means: number[][]; log_scales: number[][]; rotations_wxyz: number[][]; rgb: number[][]; alpha: number[]; sh1?: number[][] };
    tolerances: {
      decoded: { position_m: number; log_scale: number; scale_relative: number; rotation: number; rgba: number; sh1: number };
      original: { position_m: number; log_scale: number; rotation_angle_rad: number; colour: number; sh1: number };
    };
  }>;
}

if (!dir) {
  describe.skip("C++ tile fixture (RMGS_VIEWER_FIXTURE_DIR is not set)", () => {
    it("decodes the C++ frames", () => {});
  });
  console.warn("fixture.test: skipped, RMGS_VIEWER_FIXTURE_DIR is not set");
} else {
  describe(`C++ tile fixture in ${dir}`, () => {
    it("has expected.json and the frames it names", () => {
      expect(existsSync(join(dir, "expected.json")), `${dir}/expected.json`).toBe(true);
    });

    const expectedPath = join(dir, "expected.json");
    const expected: Expected | null = existsSync(expectedPath) ? (JSON.parse(readFileSync(expectedPath, "utf8")) as Expected) : null;

    it("is protocol version 1 and holds the three documented tiles", () => {
      expect(expected).not.toBeNull();
      expect(expected!.protocol_version).toBe(1);
      expect(expected!.tiles.map((t) => t.file).sort()).toEqual(["tile_empty.bin", "tile_plain.bin", "tile_sh1.bin"]);
    });

    for (const t of expected?.tiles ?? []) {
      it(`decodes ${t.file} as the C++ decoder does, within the codec's bounds of the originals`, () => {
        const bytes = new Uint8Array(readFileSync(join(dir, t.file)));
        expect(bytes.byteLength).toBe(t.bytes);
        const h = parseTileHeader(bytes);
        expect(bytes[0]).toBe(t.header.opcode);
        expect([h.kx, h.ky, h.kz]).toEqual(t.header.key);
        expect(h.version).toBe(t.header.version);
        expect(h.count).toBe(t.header.count);
        expect(h.hasSh1).toBe((t.header.flags & 1) === 1);
        expect(h.size).toBeCloseTo(t.header.tile_size_m, 6);
        expect(h.lmin).toBeCloseTo(t.header.lmin, 5);
        expect(h.lmax).toBeCloseTo(t.header.lmax, 5);
        expect(h.c1).toBeCloseTo(t.header.c1, 6);

        const d = decodeTileFrame(bytes, decompressExact);
        const n = d.count;
        const tol = t.tolerances.decoded;
        const orig = t.tolerances.original;
        expect(t.decoded.means.length).toBe(n);
        let worst = { pos: 0, log: 0, scaleRel: 0, rot: 0, rgba: 0, sh1: 0, oPos: 0, oLog: 0, oAngle: 0, oColour: 0, oSh1: 0 };
        for (let i = 0; i < n; i++) {
          const q = [d.quaternions[4 * i + 3]!, d.quaternions[4 * i]!, d.quaternions[4 * i + 1]!, d.quaternions[4 * i + 2]!];
          for (let a = 0; a < 3; a++) {
            const mean = d.centers[3 * i + a]!;
            const scale = d.scales[3 * i + a]!;
            worst.pos = Math.max(worst.pos, Math.abs(mean - t.decoded.means[i]![a]!));
            worst.log = Math.max(worst.log, Math.abs(Math.log(scale) - t.decoded.log_scales[i]![a]!));
            worst.scaleRel = Math.max(worst.scaleRel, Math.abs(scale / t.decoded.scales[i]![a]! - 1));
            worst.oPos = Math.max(worst.oPos, Math.abs(mean - t.original.means[i]![a]!));
            worst.oLog = Math.max(worst.oLog, Math.abs(Math.log(scale) - t.original.log_scales[i]![a]!));
            worst.oColour = Math.max(worst.oColour, Math.abs(d.rgba[4 * i + a]! / 255 - t.original.rgb[i]![a]!));
          }
          worst.oColour = Math.max(worst.oColour, Math.abs(d.rgba[4 * i + 3]! / 255 - t.original.alpha[i]!));
          for (let a = 0; a < 4; a++) {
            worst.rot = Math.max(worst.rot, Math.abs(q[a]! - t.decoded.rotations_wxyz[i]![a]!));
            worst.rgba = Math.max(worst.rgba, Math.abs(d.rgba[4 * i + a]! - t.decoded.rgba[i]![a]!));
          }
          const o = t.original.rotations_wxyz[i]!;
          worst.oAngle = Math.max(worst.oAngle, quaternionAngle(q, o));
          if (d.sh1) {
            for (let k = 0; k < 9; k++) {
              worst.sh1 = Math.max(worst.sh1, Math.abs(d.sh1[9 * i + k]! - t.decoded.sh1![i]![k]!));
              worst.oSh1 = Math.max(worst.oSh1, Math.abs(d.sh1[9 * i + k]! - t.original.sh1![i]![k]!));
            }
          }
        }
        expect(worst.pos).toBeLessThanOrEqual(tol.position_m);
        expect(worst.log).toBeLessThanOrEqual(tol.log_scale);
        expect(worst.scaleRel).toBeLessThanOrEqual(tol.scale_relative);
        expect(worst.rot).toBeLessThanOrEqual(tol.rotation);
        expect(worst.rgba).toBeLessThanOrEqual(tol.rgba);
        expect(worst.sh1).toBeLessThanOrEqual(tol.sh1);
        expect(worst.oPos).toBeLessThanOrEqual(orig.position_m);
        expect(worst.oLog).toBeLessThanOrEqual(orig.log_scale);
        expect(worst.oAngle).toBeLessThanOrEqual(orig.rotation_angle_rad);
        expect(worst.oColour).toBeLessThanOrEqual(orig.colour);
        if (d.sh1) expect(worst.oSh1).toBeLessThanOrEqual(orig.sh1);
        expect(d.sh1 !== null).toBe((t.header.flags & 1) === 1);
      });
    }
  });
}
