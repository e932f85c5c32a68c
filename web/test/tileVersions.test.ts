import { describe, expect, it } from "vitest";
import { TileVersions } from "../src/scene/tileVersions";
import type { TileHeader } from "../src/protocol/tile";

const h = (kx: number, version: number): TileHeader => ({ kx, ky: 0, kz: 0, version, count: 1, hasSh1: false, size: 8, lmin: 0, lmax: 1, c1: 0 });

describe("tile versions", () => {
  it("accepts only newer versions per key and counts the stale ones", () => {
    const v = new TileVersions();
    expect(v.accept(h(0, 3))).toBe(true);
    expect(v.accept(h(0, 3))).toBe(false);
    expect(v.accept(h(0, 2))).toBe(false);
    expect(v.accept(h(1, 1))).toBe(true);
    expect(v.accept(h(0, 4))).toBe(true);
    expect(v.stale).toBe(2);
  });

  it("drops a decode that finished after a newer version or a new subscription", () => {
    const v = new TileVersions();
    v.accept(h(0, 1));
    const epoch = v.epoch;
    v.accept(h(0, 2));
    expect(v.isCurrent(h(0, 1), epoch)).toBe(false);
    expect(v.isCurrent(h(0, 2), epoch)).toBe(true);
    v.reset();
    expect(v.isCurrent(h(0, 2), epoch)).toBe(false);
    expect(v.accept(h(0, 1))).toBe(true); // after a resubscribe the server starts over
  });
});
