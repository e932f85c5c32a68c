import { parseDefault, parseMapList, parseSession } from "../protocol/api";
import type { Target } from "../protocol/control";
import { ApiError, getJson } from "./api";

export type Resolved = { kind: "session"; id: string; live: boolean } | { kind: "map"; id: string };

/**
 * Checks the page's target over HTTP before opening the socket, because a browser hides
 * the status of a refused WebSocket upgrade: this is where 401 and unknown ids surface.
 * Null means there is nothing to show yet (no session and no map).
 */
export async function resolveTarget(target: Target, token: string | null): Promise<Resolved | null> {
  if (target.kind === "session") {
    try {
      const s = parseSession(await getJson(`/api/v1/sessions/${encodeURIComponent(target.id)}`, token));
      return { kind: "session", id: s.id, live: s.live };
    } catch (e) {
      if (e instanceof ApiError && e.status === 404) throw new ApiError(404, `unknown session ${target.id}`);
      throw e;
    }
  }
  if (target.kind === "map") {
    const maps = parseMapList(await getJson("/api/v1/maps", token));
    if (!maps.some((m) => m.id === target.id)) throw new ApiError(404, `unknown map ${target.id}`);
    return { kind: "map", id: target.id };
  }
  const d = parseDefault(await getJson("/api/v1/default", token));
  if ("session" in d) return { kind: "session", id: d.session, live: true };
  if ("map" in d) return { kind: "map", id: d.map };
  return null;
}
