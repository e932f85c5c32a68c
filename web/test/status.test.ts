import { describe, expect, it } from "vitest";
import { ProtocolError } from "../src/protocol/errors";
import { parseStatus } from "../src/protocol/status";

const enc = (s: string) => {
  const b = new TextEncoder().encode(s);
  const out = new Uint8Array(b.byteLength + 1);
  out[0] = 3;
  out.set(b, 1);
  return out;
};
const faultOf = (f: () => unknown) => {
  try { f(); } catch (e) { return e instanceof ProtocolError ? e.fault : "other"; }
  return "none";
};

describe("status frame", () => {
  it("reads every documented field", () => {
    const s = parseStatus(enc(JSON.stringify({
      state: "tracking", frames: 120, keyframes: 12, segments: 1, gaussians: 34567, loop_closures: 2,
      real_time_factor: 1.7, sensor_time_s: 12.5, optimizer_iterations: 900, packets_accepted: 130,
      packets_rejected: 0, queues: [{ name: "frames", depth: 3, capacity: 64 }], live: true, tiles: 9,
      tile_latency_ms: { count: 20, p50: 140, p95: 410, max: 600 },
      tracking: {
        frames: 118, latency_p50_ms: 14.5, latency_p99_ms: 44, latency_max_ms: 61, latency_last_ms: 12,
        late: 2, dropped: 5, resets: 1, shed_level: 1, optimizer_iterations_shed: 30, keyframes_shed: 3,
      },
    })));
    expect(s).toMatchObject({ state: "tracking", frames: 120, gaussians: 34567, loopClosures: 2, realTimeFactor: 1.7, live: true, tiles: 9 });
    expect(s.queues).toEqual([{ name: "frames", depth: 3, capacity: 64 }]);
    expect(s.tileLatencyMs).toEqual({ count: 20, p50: 140, p95: 410, max: 600 });
    expect(s.tracking).toEqual({
      frames: 118, latencyP50Ms: 14.5, latencyP99Ms: 44, latencyMaxMs: 61, latencyLastMs: 12, late: 2,
      dropped: 5, resets: 1, shedLevel: 1, optimizerIterationsShed: 30, keyframesShed: 3,
    });
  });

  it("leaves absent fields null (latency before the first ack)", () => {
    const s = parseStatus(enc("{}"));
    expect(s.tileLatencyMs).toBeNull();
    expect(s.tracking).toBeNull();
    expect(s.frames).toBeNull();
    expect(s.queues).toEqual([]);
  });

  it("refuses bad JSON, bad UTF-8, wrong types and a wrong opcode", () => {
    expect(faultOf(() => parseStatus(enc("{not json")))).toBe("bad_json");
    expect(faultOf(() => parseStatus(new Uint8Array([3, 0xff, 0xfe])))).toBe("bad_json");
    expect(faultOf(() => parseStatus(enc("[1,2]")))).toBe("bad_message");
    expect(faultOf(() => parseStatus(enc('{"frames": "12"}')))).toBe("bad_message");
    expect(faultOf(() => parseStatus(enc('{"queues": [{"name": "x"}]}')))).toBe("bad_message");
    expect(faultOf(() => parseStatus(enc('{"tile_latency_ms": {"count": 1}}')))).toBe("bad_message");
    expect(faultOf(() => parseStatus(enc('{"tracking": {"frames": 1}}')))).toBe("bad_message");
    expect(faultOf(() => parseStatus(new Uint8Array([1, 123, 125])))).toBe("bad_opcode");
    expect(faultOf(() => parseStatus(new Uint8Array(0)))).toBe("short_frame");
  });
});
