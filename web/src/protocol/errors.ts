/**
 * Why a server message was refused. The viewer counts these per reason and shows them
 * in the statistics panel instead of throwing: a bad frame must never stop the view.
 */
export type ProtocolFault =
  | "bad_opcode"
  | "short_frame"
  | "size_mismatch"
  | "bad_header"
  | "bad_payload"
  | "bad_json"
  | "bad_message";

export class ProtocolError extends Error {
  readonly fault: ProtocolFault;
  constructor(fault: ProtocolFault, message: string) {
    super(message);
    this.name = "ProtocolError";
    this.fault = fault;
  }
}

/** Tally of refused messages by fault, for the panel and the test hook. */
export class FaultCounter {
  private readonly counts = new Map<ProtocolFault, number>();
  private lastMessage = "";

  record(error: ProtocolError): void {
    this.counts.set(error.fault, (this.counts.get(error.fault) ?? 0) + 1);
    this.lastMessage = error.message;
  }

  total(): number {
    let n = 0;
    for (const c of this.counts.values()) n += c;
    return n;
  }

  summary(): string {
    if (this.counts.size === 0) return "none";
    const parts = [...this.counts.entries()].map(([k, v]) => `${k}=${v}`);
    return `${parts.join(" ")} (last: ${this.lastMessage})`;
  }
}
