import { createReadStream, existsSync, statSync } from "node:fs";
import { createServer, type IncomingMessage, type ServerResponse } from "node:http";
import type { AddressInfo } from "node:net";
import { extname, join, normalize } from "node:path";
import { WebSocketServer, type WebSocket } from "ws";
import { MockSession } from "./session";

/**
 * A stand-in for rmgs-server's viewer port (web/PROTOCOL.md): static files, the JSON API
 * and the WebSocket, streaming a MockSession. Used to develop and test the page without
 * the C++ server; the e2e test in tests/e2e uses the real one.
 */
export interface MockOptions {
  distDir: string;
  token?: string;
  /** Extra frames the viewer must refuse and count: an unknown opcode, a truncated tile. */
  badFrames?: boolean;
  spacing?: number;
  sweepSeconds?: number;
}

export interface MockServer {
  url: string;
  acks: number;
  latenciesMs: number[];
  close(): Promise<void>;
}

const TYPES: Record<string, string> = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".wasm": "application/wasm", ".json": "application/json" };

export async function startMockServer(opt: MockOptions): Promise<MockServer> {
  const live = new MockSession("ses-1", true, opt.spacing);
  const stored = new MockSession("map-1", false, opt.spacing);
  const started = Date.now();
  const sweepMs = (opt.sweepSeconds ?? 20) * 1000;
  const state: MockServer = { url: "", acks: 0, latenciesMs: [], close: async () => {} };

  const authorized = (req: IncomingMessage): boolean => {
    if (!opt.token) return true;
    const url = new URL(req.url ?? "/", "http://x");
    return req.headers.authorization === `Bearer ${opt.token}` || url.searchParams.get("token") === opt.token;
  };
  const json = (res: ServerResponse, status: number, body: unknown) => {
    res.writeHead(status, { "content-type": "application/json" });
    res.end(JSON.stringify(body));
  };
  const sessionJson = () => ({ id: live.id, map_id: "map-1", name: "mock walk", created_ns: started * 1e6, live: true, state: "tracking", frames: live.frames, keyframes: live.keyframes.length, segments: 1, gaussians: live.gaussians(), loop_closures: 0, real_time_factor: 1.5 });

  const server = createServer((req, res) => {
    const url = new URL(req.url ?? "/", "http://x");
    const path = decodeURIComponent(url.pathname);
    if (path.startsWith("/api/")) {
      if (!authorized(req)) return json(res, 401, { error: "missing or wrong token" });
      if (path === "/api/v1/sessions") return json(res, 200, { sessions: [sessionJson()] });
      if (path === "/api/v1/maps") return json(res, 200, { maps: [{ id: "map-1", name: "mock room", created_ns: started * 1e6, updated_ns: Date.now() * 1e6, segments: 1, keyframes: 0, gaussians: stored.gaussians(), bounds: { min: [-3, -3, 0], max: [3, 3, 2.5] } }] });
      if (path === "/api/v1/default") return json(res, 200, { session: live.id });
      if (path === `/api/v1/sessions/${live.id}`) return json(res, 200, sessionJson());
      return json(res, 404, { error: `unknown: ${path}` });
    }
    if (path.includes("..")) return json(res, 400, { error: "bad path" });
    const file = normalize(join(opt.distDir, path === "/" ? "index.html" : path));
    if (!existsSync(file) || !statSync(file).isFile()) return json(res, 404, { error: "not found" });
    res.writeHead(200, { "content-type": TYPES[extname(file)] ?? "application/octet-stream" });
    createReadStream(file).pipe(res);
  });

  const wss = new WebSocketServer({ noServer: true });
  server.on("upgrade", (req, socket, head) => {
    if (new URL(req.url ?? "/", "http://x").pathname !== "/ws") return socket.destroy();
    if (!authorized(req)) {
      socket.end("HTTP/1.1 401 Unauthorized\r\ncontent-length: 0\r\n\r\n");
      return;
    }
    wss.handleUpgrade(req, socket, head, (ws) => serveClient(ws));
  });

  function serveClient(ws: WebSocket): void {
    let session: MockSession | null = null;
    let sent = new Map<string, number>();
    let greeted = false;
    const timer = setInterval(() => {
      live.advanceTo(((Date.now() - started) / sweepMs) * 2 * Math.PI);
      if (!session || ws.bufferedAmount > 4 << 20) return;
      const status = { state: "tracking", frames: session.frames, keyframes: session.keyframes.length, segments: 1, gaussians: session.gaussians(), loop_closures: 0, real_time_factor: 1.2 + 0.3 * Math.sin(Date.now() / 2000), sensor_time_s: (Date.now() - started) / 1000, optimizer_iterations: 0, packets_accepted: session.frames, packets_rejected: 0, queues: [{ name: "frames", depth: 2, capacity: 16 }, { name: "mapping", depth: 1, capacity: 4 }], live: session.live, tiles: session.tileVersions().size, ...latency() };
      ws.send(Buffer.concat([Buffer.from([0x03]), Buffer.from(JSON.stringify(status))]));
      ws.send(session.trajectoryFrame());
      for (const [key, version] of session.tileVersions()) {
        if ((sent.get(key) ?? 0) >= version) continue;
        sent.set(key, version);
        ws.send(session.tileFrame(key));
      }
    }, 250);
    const latency = () => {
      const l = [...state.latenciesMs].sort((a, b) => a - b);
      if (l.length === 0) return {};
      const at = (p: number) => l[Math.min(l.length - 1, Math.floor(p * l.length))]!;
      return { tile_latency_ms: { count: l.length, p50: at(0.5), p95: at(0.95), max: l[l.length - 1]! } };
    };
    ws.on("message", (data, isBinary) => {
      if (isBinary) return ws.send(JSON.stringify({ type: "error", message: "the client sends only text frames" }));
      let m: { type?: string; version?: number; session?: string; map?: string; tiles?: number[][] };
      try {
        m = JSON.parse(String(data));
      } catch {
        return ws.send(JSON.stringify({ type: "error", message: "malformed message" }));
      }
      if (!greeted && m.type !== "hello") return ws.send(JSON.stringify({ type: "error", message: "hello must be first" }));
      if (m.type === "hello") {
        greeted = true;
        ws.send(JSON.stringify({ type: "hello", version: 1, server: "rmgs-mock 0", tile_size_m: 8 }));
        if (m.version !== 1) ws.close();
      } else if (m.type === "subscribe") {
        const target = m.map ? (m.map === stored.id ? stored : null) : m.session ? (m.session === live.id ? live : null) : live;
        if (!target) return ws.send(JSON.stringify({ type: "error", message: `unknown ${m.map ? "map" : "session"}` }));
        session = target;
        sent = new Map();
        ws.send(JSON.stringify(target.live ? { type: "subscribed", session: target.id, live: true, sh_degree: 0 } : { type: "subscribed", map: target.id, live: false, sh_degree: 0 }));
        if (opt.badFrames) {
          ws.send(Buffer.from([0x7f, 1, 2, 3]));
          const first = target.tileVersions().keys().next();
          if (!first.done) ws.send(target.tileFrame(first.value).subarray(0, 30));
        }
      } else if (m.type === "ack") {
        for (const t of m.tiles ?? []) {
          state.acks++;
          if (session) state.latenciesMs.push(Date.now() - session.changedAt(t.slice(0, 3).join(",")));
        }
      }
    });
    ws.on("close", () => clearInterval(timer));
  }

  await new Promise<void>((ok) => server.listen(0, "127.0.0.1", ok));
  const port = (server.address() as AddressInfo).port;
  state.url = `http://127.0.0.1:${port}`;
  state.close = () =>
    new Promise<void>((ok) => {
      for (const c of wss.clients) c.terminate();
      server.close(() => ok());
    });
  return state;
}
