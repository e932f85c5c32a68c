import type { Target } from "../protocol/control";

/** What the page URL asks for (PROTOCOL.md, "Page URLs"), plus the token to pass on. */
export interface Route {
  view: "list" | "live";
  target: Target;
  token: string | null;
}

export function parseRoute(search: string): Route {
  const p = new URLSearchParams(search);
  const token = p.get("token");
  if (p.has("list")) return { view: "list", target: { kind: "default" }, token };
  const session = p.get("session");
  if (session) return { view: "live", target: { kind: "session", id: session }, token };
  const map = p.get("map");
  if (map) return { view: "live", target: { kind: "map", id: map }, token };
  return { view: "live", target: { kind: "default" }, token };
}

/** A page link that keeps the token, so navigating from the list stays authenticated. */
export function pageLink(query: Record<string, string>, token: string | null): string {
  const p = new URLSearchParams(query);
  if (token) p.set("token", token);
  const s = p.toString().replace(/=(&|$)/g, "$1"); // "?list" rather than "?list="
  return s ? `?${s}` : "./";
}
