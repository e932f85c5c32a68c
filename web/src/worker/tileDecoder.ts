import { ProtocolError } from "../protocol/errors";
import type { PackedTile } from "./sparkPacking";
import type { DecodeReply, DecodeRequest } from "./messages";

/** Main-thread side of the decoder worker: frames in, decoded tiles out, in order per call. */
export class TileDecoder {
  private readonly worker: Worker;
  private nextId = 1;
  private readonly pending = new Map<number, { resolve: (t: PackedTile) => void; reject: (e: ProtocolError) => void }>();

  constructor() {
    this.worker = new Worker(new URL("./decoder.worker.ts", import.meta.url), { type: "module" });
    this.worker.onmessage = (event: MessageEvent<DecodeReply>) => this.settle(event.data);
    this.worker.onerror = (event) => {
      // A crashed worker fails every request in flight rather than leaving them hanging.
      const error = new ProtocolError("bad_payload", `decoder worker: ${event.message}`);
      for (const p of this.pending.values()) p.reject(error);
      this.pending.clear();
    };
  }

  /** Transfers `frame` to the worker; the caller must not use it afterwards. */
  decode(frame: ArrayBuffer): Promise<PackedTile> {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      const request: DecodeRequest = { id, frame };
      this.worker.postMessage(request, [frame]);
    });
  }

  inFlight(): number {
    return this.pending.size;
  }

  private settle(reply: DecodeReply): void {
    const p = this.pending.get(reply.id);
    if (!p) return;
    this.pending.delete(reply.id);
    if (reply.ok) p.resolve(reply.tile);
    else p.reject(new ProtocolError(reply.fault, reply.message));
  }
}
