import { asObject, optArray, optBool, optNumber, optString, reqString, type JsonObject } from "./json";
import { ProtocolError } from "./errors";

/** JSON of the HTTP API (PROTOCOL.md, "HTTP"), validated. */
export interface SessionInfo {
  id: string;
  mapId: string | null;
  name: string;
  createdNs: number | null;
  live: boolean;
  state: string | null;
  frames: number | null;
  keyframes: number | null;
  gaussians: number | null;
  loopClosures: number | null;
  realTimeFactor: number | null;
}

export interface MapInfo {
  id: string;
  name: string;
  createdNs: number | null;
  updatedNs: number | null;
  keyframes: number | null;
  gaussians: number | null;
  bounds: { min: [number, number, number]; max: [number, number, number] } | null;
}

export type DefaultTarget = { session: string } | { map: string } | Record<string, never>;

export function parseSession(value: unknown): SessionInfo {
  const o = asObject(value, "session");
  const W = "session";
  return {
    id: reqString(o, "id", W),
    mapId: optString(o, "map_id", W),
    name: optString(o, "name", W) ?? "",
    createdNs: optNumber(o, "created_ns", W),
    live: optBool(o, "live", W) ?? false,
    state: optString(o, "state", W),
    frames: optNumber(o, "frames", W),
    keyframes: optNumber(o, "keyframes", W),
    gaussians: optNumber(o, "gaussians", W),
    loopClosures: optNumber(o, "loop_closures", W),
    realTimeFactor: optNumber(o, "real_time_factor", W),
  };
}

function vec3(o: JsonObject, key: string): [number, number, number] {
  const a = optArray(o, key, "map bounds");
  if (!a || a.length !== 3 || !a.every((x) => typeof x === "number" && Number.isFinite(x))) {
    throw new ProtocolError("bad_message", `map bounds: "${key}" is not three numbers`);
  }
  return a as [number, number, number];
}

export function parseMap(value: unknown): MapInfo {
  const o = asObject(value, "map");
  const W = "map";
  const b = o["bounds"];
  let bounds: MapInfo["bounds"] = null;
  if (b !== undefined && b !== null) {
    const bo = asObject(b, "map bounds");
    bounds = { min: vec3(bo, "min"), max: vec3(bo, "max") };
  }
  return {
    id: reqString(o, "id", W),
    name: optString(o, "name", W) ?? "",
    createdNs: optNumber(o, "created_ns", W),
    updatedNs: optNumber(o, "updated_ns", W),
    keyframes: optNumber(o, "keyframes", W),
    gaussians: optNumber(o, "gaussians", W),
    bounds,
  };
}

export function parseSessionList(value: unknown): SessionInfo[] {
  const list = optArray(asObject(value, "session list"), "sessions", "session list");
  if (!list) throw new ProtocolError("bad_message", 'session list has no "sessions"');
  return list.map(parseSession);
}

export function parseMapList(value: unknown): MapInfo[] {
  const list = optArray(asObject(value, "map list"), "maps", "map list");
  if (!list) throw new ProtocolError("bad_message", 'map list has no "maps"');
  return list.map(parseMap);
}

export function parseDefault(value: unknown): DefaultTarget {
  const o = asObject(value, "default");
  const session = optString(o, "session", "default");
  if (session !== null) return { session };
  const map = optString(o, "map", "default");
  if (map !== null) return { map };
  return {};
}
