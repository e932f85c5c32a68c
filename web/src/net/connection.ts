import { ackMessage, helloMessage, parseServerControl, subscribeMessage, type ServerControl, type Target } from "../protocol/control";
import { ProtocolError } from "../protocol/errors";
import { OP_STATUS, OP_TILE, OP_TRAJECTORY, PROTOCOL_VERSION } from "../protocol/opcodes";
import { Backoff } from "./backoff";

export interface ConnectionEvents {
  onControl(message: ServerControl): void;
  onTile(frame: ArrayBuffer): void;
  onTrajectory(frame: Uint8Array): void;
  onStatus(frame: Uint8Array): void;
  onFault(error: ProtocolError): void;
  /** `retryInMs` is null when the socket opened, else the delay before the next attempt. */
  onState(connected: boolean, retryInMs: number | null): void;
}

export function socketUrl(location: Location, token: string | null): string {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  const q = token ? `?token=${encodeURIComponent(token)}` : "";
  return `${scheme}//${location.host}/ws${q}`;
}

/**
 * The viewer WebSocket: hello, subscribe, frames routed by opcode, reconnect with backoff.
 * After a reconnect it subscribes again; the server then resends every tile.
 */
export class Connection {
  private socket: WebSocket | null = null;
  private readonly backoff = new Backoff();
  private closed = false;
  private retryTimer: ReturnType<typeof setTimeout> | null = null;

  constructor(private readonly url: string, private target: Target, private readonly events: ConnectionEvents) {}

  open(): void {
    this.closed = false;
    this.connect();
  }

  close(): void {
    this.closed = true;
    if (this.retryTimer) clearTimeout(this.retryTimer);
    this.socket?.close();
  }

  subscribe(target: Target): void {
    this.target = target;
    this.sendText(subscribeMessage(target));
  }

  ack(tiles: ReadonlyArray<readonly [number, number, number, number]>): void {
    if (tiles.length > 0) this.sendText(ackMessage(tiles));
  }

  private sendText(text: string): void {
    if (this.socket?.readyState === WebSocket.OPEN) this.socket.send(text);
  }

  private connect(): void {
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.socket = ws;
    ws.onopen = () => {
      ws.send(helloMessage(PROTOCOL_VERSION));
    };
    ws.onmessage = (event: MessageEvent<unknown>) => this.receive(event.data);
    ws.onclose = () => {
      if (this.socket !== ws) return;
      this.socket = null;
      if (this.closed) return;
      const delay = this.backoff.next();
      this.events.onState(false, delay);
      this.retryTimer = setTimeout(() => this.connect(), delay);
    };
  }

  private receive(data: unknown): void {
    if (typeof data === "string") {
      let message: ServerControl;
      try {
        message = parseServerControl(data);
      } catch (e) {
        this.fault(e);
        return;
      }
      if (message.type === "hello") {
        if (message.version !== PROTOCOL_VERSION) {
          // Not a bad frame but a wrong pairing: shown on the page, and no reconnect loop.
          this.close();
          this.events.onControl({ type: "error", message: `the server speaks viewer protocol ${message.version}, this page ${PROTOCOL_VERSION}` });
          return;
        }
        this.backoff.reset();
        this.events.onState(true, null);
        this.sendText(subscribeMessage(this.target));
      }
      this.events.onControl(message);
      return;
    }
    if (!(data instanceof ArrayBuffer)) {
      this.events.onFault(new ProtocolError("bad_message", "WebSocket frame of unexpected type"));
      return;
    }
    if (data.byteLength === 0) {
      this.events.onFault(new ProtocolError("short_frame", "empty binary frame"));
      return;
    }
    const op = new Uint8Array(data, 0, 1)[0];
    if (op === OP_TILE) this.events.onTile(data);
    else if (op === OP_TRAJECTORY) this.events.onTrajectory(new Uint8Array(data));
    else if (op === OP_STATUS) this.events.onStatus(new Uint8Array(data));
    else this.events.onFault(new ProtocolError("bad_opcode", `binary frame with opcode 0x${(op ?? 0).toString(16)}`));
  }

  private fault(e: unknown): void {
    if (e instanceof ProtocolError) this.events.onFault(e);
    else this.events.onFault(new ProtocolError("bad_message", e instanceof Error ? e.message : String(e)));
  }
}
