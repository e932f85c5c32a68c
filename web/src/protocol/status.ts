import { ProtocolError } from "./errors";
import { asObject, optArray, optBool, optNumber, optString, parseJsonObject, reqNumber, reqString } from "./json";
import { OP_STATUS } from "./opcodes";

export interface QueueDepth {
  name: string;
  depth: number;
  capacity: number;
}

export interface TileLatency {
  count: number;
  p50: number;
  p95: number;
  max: number;
}

/** How the server's front-end kept up (PROTOCOL.md, issue 19): latency from a packet's
 * arrival to its pose, frames late / dropped, resets, and the mapping work shed. */
export interface Tracking {
  frames: number;
  latencyP50Ms: number;
  latencyP99Ms: number;
  latencyMaxMs: number;
  latencyLastMs: number;
  late: number;
  dropped: number;
  resets: number;
  shedLevel: number;
  optimizerIterationsShed: number;
  keyframesShed: number;
}

/** 0x03 status (PROTOCOL.md); fields the server may omit are null. */
export interface Status {
  state: string | null;
  frames: number | null;
  keyframes: number | null;
  segments: number | null;
  gaussians: number | null;
  loopClosures: number | null;
  realTimeFactor: number | null;
  sensorTimeS: number | null;
  optimizerIterations: number | null;
  packetsAccepted: number | null;
  packetsRejected: number | null;
  queues: QueueDepth[];
  live: boolean | null;
  tiles: number | null;
  tileLatencyMs: TileLatency | null;
  tracking: Tracking | null;
}

const utf8 = new TextDecoder("utf-8", { fatal: true });
const W = "status";

export function parseStatus(frame: Uint8Array): Status {
  if (frame.byteLength < 1) throw new ProtocolError("short_frame", "empty status frame");
  if (frame[0] !== OP_STATUS) throw new ProtocolError("bad_opcode", `status frame with opcode ${frame[0]}`);
  let text: string;
  try {
    text = utf8.decode(frame.subarray(1));
  } catch {
    throw new ProtocolError("bad_json", "status is not UTF-8");
  }
  const o = parseJsonObject(text, W);
  const queues = (optArray(o, "queues", W) ?? []).map((q, i) => {
    const e = asObject(q, `status queue ${i}`);
    return { name: reqString(e, "name", W), depth: reqNumber(e, "depth", W), capacity: reqNumber(e, "capacity", W) };
  });
  let tileLatencyMs: TileLatency | null = null;
  if (o["tile_latency_ms"] !== undefined && o["tile_latency_ms"] !== null) {
    const l = asObject(o["tile_latency_ms"], "status tile_latency_ms");
    tileLatencyMs = { count: reqNumber(l, "count", W), p50: reqNumber(l, "p50", W), p95: reqNumber(l, "p95", W), max: reqNumber(l, "max", W) };
  }
  let tracking: Tracking | null = null;
  if (o["tracking"] !== undefined && o["tracking"] !== null) {
    const t = asObject(o["tracking"], "status tracking");
    const n = (k: string) => reqNumber(t, k, W);
    tracking = {
      frames: n("frames"), latencyP50Ms: n("latency_p50_ms"), latencyP99Ms: n("latency_p99_ms"),
      latencyMaxMs: n("latency_max_ms"), latencyLastMs: n("latency_last_ms"), late: n("late"),
      dropped: n("dropped"), resets: n("resets"), shedLevel: n("shed_level"),
      optimizerIterationsShed: n("optimizer_iterations_shed"), keyframesShed: n("keyframes_shed"),
    };
  }
  return {
    state: optString(o, "state", W),
    frames: optNumber(o, "frames", W),
    keyframes: optNumber(o, "keyframes", W),
    segments: optNumber(o, "segments", W),
    gaussians: optNumber(o, "gaussians", W),
    loopClosures: optNumber(o, "loop_closures", W),
    realTimeFactor: optNumber(o, "real_time_factor", W),
    sensorTimeS: optNumber(o, "sensor_time_s", W),
    optimizerIterations: optNumber(o, "optimizer_iterations", W),
    packetsAccepted: optNumber(o, "packets_accepted", W),
    packetsRejected: optNumber(o, "packets_rejected", W),
    queues,
    live: optBool(o, "live", W),
    tiles: optNumber(o, "tiles", W),
    tileLatencyMs,
    tracking,
  };
}
