import { FaultCounter, ProtocolError } from "../protocol/errors";
import { parseTileHeader, tileKeyString, type TileHeader } from "../protocol/tile";
import type { PackedTile } from "../worker/sparkPacking";
import type { TileDecoder } from "../worker/tileDecoder";
import type { SplatChunks } from "./splatChunks";
import { TileVersions } from "./tileVersions";

type Ack = [number, number, number, number];

/** Decodes in the worker at once; more would only queue frames a newer version may replace. */
const MAX_DECODES_IN_FLIGHT = 2;
/** Chunk meshes rebuilt per rendered frame, so a burst of tiles does not stall one frame. */
const MAX_REBUILDS_PER_FRAME = 4;

/**
 * Tile frames → worker → splat meshes, latest wins at every stage: a stale frame is dropped
 * by its header, a frame still waiting for the worker is replaced by a newer one of the
 * same tile, and a decoded tile is dropped if a newer version was accepted meanwhile.
 * Acks for the tiles handed to the renderer are sent once per frame.
 */
export class TileFeed {
  readonly versions = new TileVersions();
  private readonly waiting = new Map<string, ArrayBuffer>();
  private readonly ready = new Map<string, PackedTile>();
  private inFlight = 0;
  private acks: Ack[] = [];
  received = 0;
  superseded = 0;

  constructor(
    private readonly decoder: TileDecoder,
    private readonly tiles: SplatChunks,
    private readonly faults: FaultCounter,
  ) {}

  push(frame: ArrayBuffer): void {
    this.received++;
    let header: TileHeader;
    try {
      header = parseTileHeader(new Uint8Array(frame));
    } catch (e) {
      this.fault(e);
      return;
    }
    if (!this.versions.accept(header)) return;
    const key = tileKeyString(header);
    if (this.waiting.has(key)) this.superseded++;
    this.waiting.set(key, frame);
    this.pump();
  }

  /** Called once per rendered frame: hands decoded tiles to their chunks, rebuilds some. */
  applyReady(): void {
    for (const [key, tile] of this.ready) {
      this.ready.delete(key);
      if (!this.versions.isCurrent(tile, this.versions.epoch)) continue;
      try {
        this.tiles.apply(tile);
      } catch (e) {
        this.fault(new ProtocolError("bad_payload", `tile ${key}: ${e instanceof Error ? e.message : String(e)}`));
      }
    }
    try {
      this.acks.push(...this.tiles.rebuild(MAX_REBUILDS_PER_FRAME));
    } catch (e) {
      this.fault(new ProtocolError("bad_payload", `splat mesh: ${e instanceof Error ? e.message : String(e)}`));
    }
  }

  /** Drops every tile: a new subscription starts from nothing. */
  reset(): void {
    this.versions.reset();
    this.waiting.clear();
    this.ready.clear();
    this.tiles.clear();
    this.acks = [];
  }

  takeAcks(): Ack[] {
    const a = this.acks;
    this.acks = [];
    return a;
  }

  backlog(): number {
    return this.waiting.size + this.inFlight + this.ready.size;
  }

  private pump(): void {
    while (this.inFlight < MAX_DECODES_IN_FLIGHT && this.waiting.size > 0) {
      const [key, frame] = this.waiting.entries().next().value as [string, ArrayBuffer];
      this.waiting.delete(key);
      const epoch = this.versions.epoch;
      this.inFlight++;
      this.decoder.decode(frame).then(
        (tile) => {
          this.inFlight--;
          if (this.versions.isCurrent(tile, epoch)) this.ready.set(key, tile);
          this.pump();
        },
        (e: unknown) => {
          this.inFlight--;
          this.fault(e);
          this.pump();
        },
      );
    }
  }

  private fault(e: unknown): void {
    this.faults.record(e instanceof ProtocolError ? e : new ProtocolError("bad_payload", e instanceof Error ? e.message : String(e)));
  }
}
