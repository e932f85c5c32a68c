import { describe, expect, it } from "vitest";
import { parseDefault, parseMapList, parseSessionList } from "../src/protocol/api";
import { ackMessage, parseServerControl, subscribeMessage } from "../src/protocol/control";
import { ProtocolError } from "../src/protocol/errors";
import { pageLink, parseRoute } from "../src/net/route";
import { Backoff } from "../src/net/backoff";

const faultOf = (f: () => unknown) => {
  try { f(); } catch (e) { return e instanceof ProtocolError ? e.fault : "other"; }
  return "none";
};

describe("control messages", () => {
  it("parses hello, subscribed and error", () => {
    expect(parseServerControl('{"type":"hello","version":1,"server":"rmgs-server 0.1","tile_size_m":8}'))
      .toEqual({ type: "hello", version: 1, server: "rmgs-server 0.1", tileSizeM: 8 });
    expect(parseServerControl('{"type":"subscribed","session":"ses-1","live":true,"sh_degree":1}'))
      .toEqual({ type: "subscribed", session: "ses-1", map: null, live: true, shDegree: 1 });
    expect(parseServerControl('{"type":"error","message":"unknown session"}')).toEqual({ type: "error", message: "unknown session" });
  });

  it("refuses unknown types, missing fields and non-objects", () => {
    expect(faultOf(() => parseServerControl('{"type":"nope"}'))).toBe("bad_message");
    expect(faultOf(() => parseServerControl('{"type":"hello"}'))).toBe("bad_message");
    expect(faultOf(() => parseServerControl('{"type":"subscribed"}'))).toBe("bad_message");
    expect(faultOf(() => parseServerControl("42"))).toBe("bad_message");
    expect(faultOf(() => parseServerControl("{"))).toBe("bad_json");
  });

  it("writes subscribe and ack as PROTOCOL.md spells them", () => {
    expect(JSON.parse(subscribeMessage({ kind: "session", id: "s" }))).toEqual({ type: "subscribe", session: "s" });
    expect(JSON.parse(subscribeMessage({ kind: "map", id: "m" }))).toEqual({ type: "subscribe", map: "m" });
    expect(JSON.parse(subscribeMessage({ kind: "default" }))).toEqual({ type: "subscribe" });
    expect(JSON.parse(ackMessage([[1, -2, 3, 4]]))).toEqual({ type: "ack", tiles: [[1, -2, 3, 4]] });
  });
});

describe("HTTP API JSON", () => {
  it("parses the session and map lists and the default target", () => {
    const s = parseSessionList({ sessions: [{ id: "ses-2", map_id: "map-1", name: "walk", created_ns: 5, live: true, state: "tracking", frames: 3 }] });
    expect(s[0]).toMatchObject({ id: "ses-2", mapId: "map-1", live: true, frames: 3 });
    const m = parseMapList({ maps: [{ id: "map-1", name: "", bounds: { min: [0, 1, 2], max: [3, 4, 5] } }, { id: "map-0", bounds: null }] });
    expect(m[0]!.bounds).toEqual({ min: [0, 1, 2], max: [3, 4, 5] });
    expect(m[1]!.bounds).toBeNull();
    expect(parseDefault({ session: "ses-2" })).toEqual({ session: "ses-2" });
    expect(parseDefault({ map: "map-1" })).toEqual({ map: "map-1" });
    expect(parseDefault({})).toEqual({});
  });

  it("refuses malformed lists", () => {
    expect(faultOf(() => parseSessionList({}))).toBe("bad_message");
    expect(faultOf(() => parseSessionList({ sessions: [{ name: "no id" }] }))).toBe("bad_message");
    expect(faultOf(() => parseMapList({ maps: [{ id: "m", bounds: { min: [0, 1], max: [1, 2, 3] } }] }))).toBe("bad_message");
  });
});

describe("page routes and reconnect delays", () => {
  it("reads the view, the target and the token from the URL", () => {
    expect(parseRoute("")).toEqual({ view: "live", target: { kind: "default" }, token: null });
    expect(parseRoute("?list&token=abc")).toEqual({ view: "list", target: { kind: "default" }, token: "abc" });
    expect(parseRoute("?session=ses-3")).toEqual({ view: "live", target: { kind: "session", id: "ses-3" }, token: null });
    expect(parseRoute("?map=map-1&token=t")).toEqual({ view: "live", target: { kind: "map", id: "map-1" }, token: "t" });
    expect(pageLink({ list: "" }, "t")).toBe("?list&token=t");
    expect(pageLink({ map: "m 1" }, null)).toBe("?map=m+1");
  });

  it("doubles the delay up to the cap and starts over after a reset", () => {
    const b = new Backoff(500, 4000);
    expect([b.next(), b.next(), b.next(), b.next(), b.next()]).toEqual([500, 1000, 2000, 4000, 4000]);
    b.reset();
    expect(b.next()).toBe(500);
  });
});
