import { ProtocolError } from "./errors";
import { optBool, optNumber, optString, parseJsonObject, reqNumber, reqString } from "./json";

/** Server → client JSON text frames (PROTOCOL.md, "Control"). */
export type ServerControl =
  | { type: "hello"; version: number; server: string; tileSizeM: number | null }
  | { type: "subscribed"; session: string | null; map: string | null; live: boolean; shDegree: number }
  | { type: "error"; message: string };

/** What the client subscribes to; `default` asks the server for /api/v1/default. */
export type Target = { kind: "session"; id: string } | { kind: "map"; id: string } | { kind: "default" };

const W = "control message";

export function parseServerControl(text: string): ServerControl {
  const o = parseJsonObject(text, W);
  const type = reqString(o, "type", W);
  switch (type) {
    case "hello":
      return { type, version: reqNumber(o, "version", W), server: optString(o, "server", W) ?? "", tileSizeM: optNumber(o, "tile_size_m", W) };
    case "subscribed": {
      const session = optString(o, "session", W);
      const map = optString(o, "map", W);
      if (session === null && map === null) throw new ProtocolError("bad_message", "subscribed names neither a session nor a map");
      const shDegree = optNumber(o, "sh_degree", W) ?? 0;
      return { type, session, map, live: optBool(o, "live", W) ?? false, shDegree };
    }
    case "error":
      return { type, message: optString(o, "message", W) ?? "(no message)" };
    default:
      throw new ProtocolError("bad_message", `unknown control message type "${type}"`);
  }
}

export function helloMessage(version: number): string {
  return JSON.stringify({ type: "hello", version });
}

export function subscribeMessage(target: Target): string {
  if (target.kind === "session") return JSON.stringify({ type: "subscribe", session: target.id });
  if (target.kind === "map") return JSON.stringify({ type: "subscribe", map: target.id });
  return JSON.stringify({ type: "subscribe" });
}

export function ackMessage(tiles: ReadonlyArray<readonly [number, number, number, number]>): string {
  return JSON.stringify({ type: "ack", tiles });
}
