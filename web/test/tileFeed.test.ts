import { describe, expect, it } from "vitest";
import { FaultCounter } from "../src/protocol/errors";
import { parseTileHeader } from "../src/protocol/tile";
import type { SplatChunks } from "../src/scene/splatChunks";
import { TileFeed } from "../src/scene/tileFeed";
import type { PackedTile } from "../src/worker/sparkPacking";
import type { TileDecoder } from "../src/worker/tileDecoder";
import { tileHeader } from "./support/tileEncoder";

/** A decoder whose results the test releases by hand, to order events as it likes. */
class HeldDecoder {
  held: Array<{ frame: ArrayBuffer; resolve: (t: PackedTile) => void }> = [];
  decode(frame: ArrayBuffer): Promise<PackedTile> {
    return new Promise((resolve) => this.held.push({ frame, resolve }));
  }
  release(): void {
    const h = this.held.shift()!;
    const p = parseTileHeader(new Uint8Array(h.frame));
    h.resolve({ chunk: "0,0,0", kx: p.kx, ky: p.ky, kz: p.kz, version: p.version, count: p.count, origin: [16, 16, 16],
      packed: new Uint32Array(4 * p.count), sh1: null, encoding: { rgbMin: 0, rgbMax: 1, lnScaleMin: -12, lnScaleMax: 9, sh1Max: 1 },
      boxMin: [0, 0, 0], boxMax: [1, 1, 1] });
  }
}

/** Records what reaches the scene; `rebuild` hands back one ack per applied tile. */
class RecordingChunks {
  applied: string[] = [];
  private pending: Array<[number, number, number, number]> = [];
  apply(t: PackedTile): void {
    this.applied.push(`${t.kx}@${t.version}`);
    this.pending.push([t.kx, t.ky, t.kz, t.version]);
  }
  rebuild(): Array<[number, number, number, number]> {
    const a = this.pending;
    this.pending = [];
    return a;
  }
  clear(): void {}
}

const frame = (kx: number, version: number, count = 1) =>
  tileHeader({ key: [kx, 0, 0], version, size: 8, gaussians: [], sh1: false }, count, 0, 1, 0).buffer as ArrayBuffer;
const flush = () => new Promise((ok) => setTimeout(ok, 0));

describe("tile feed", () => {
  it("decodes only the newest waiting frame of a tile and acks what reached the scene", async () => {
    const decoder = new HeldDecoder();
    const chunks = new RecordingChunks();
    const faults = new FaultCounter();
    const feed = new TileFeed(decoder as unknown as TileDecoder, chunks as unknown as SplatChunks, faults);
    feed.push(frame(1, 1)); // to the worker at once
    feed.push(frame(2, 1)); // to the worker at once (two in flight)
    feed.push(frame(3, 1)); // waits
    feed.push(frame(3, 2)); // replaces the waiting version 1
    feed.push(frame(1, 1)); // stale: dropped by its header
    expect(feed.superseded).toBe(1);
    expect(feed.versions.stale).toBe(1);
    decoder.release();
    decoder.release();
    await flush();
    decoder.release();
    await flush();
    feed.applyReady();
    expect(chunks.applied.sort()).toEqual(["1@1", "2@1", "3@2"]);
    expect(feed.takeAcks().map((a) => `${a[0]}@${a[3]}`).sort()).toEqual(["1@1", "2@1", "3@2"]);
    expect(feed.takeAcks()).toEqual([]);
    expect(faults.total()).toBe(0);
  });

  it("drops a decode that finished after a newer version arrived, and counts bad frames", async () => {
    const decoder = new HeldDecoder();
    const chunks = new RecordingChunks();
    const faults = new FaultCounter();
    const feed = new TileFeed(decoder as unknown as TileDecoder, chunks as unknown as SplatChunks, faults);
    feed.push(frame(5, 1));
    feed.push(frame(5, 2)); // second decode slot
    decoder.release(); // version 1 done, but 2 is already accepted
    decoder.release();
    await flush();
    feed.applyReady();
    expect(chunks.applied).toEqual(["5@2"]);
    feed.push(new Uint8Array([1, 0, 0]).buffer as ArrayBuffer);
    expect(faults.total()).toBe(1);
  });
});
