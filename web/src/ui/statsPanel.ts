import type { Status } from "../protocol/status";
import { el } from "./dom";
import { RtfPlot } from "./rtfPlot";

/** Live statistics: the session's counters from the status frame plus the viewer's own. */
export class StatsPanel {
  readonly element = el("div", "panel");
  readonly plot = new RtfPlot();
  private readonly rows = new Map<string, HTMLElement>();
  private readonly queues = el("div", "queues");

  constructor() {
    for (const [id, label] of [
      ["target", "view"], ["state", "state"], ["frames", "frames"], ["keyframes", "keyframes"],
      ["gaussians", "Gaussians"], ["loops", "loop closures"], ["rtf", "real-time factor"],
      ["tracking", "tracking latency"], ["trackingTrouble", "tracking late / resets"], ["shed", "mapping shed"],
      ["tiles", "tiles shown"], ["latency", "tile latency"], ["fps", "viewer fps"], ["faults", "bad frames"],
    ] as const) {
      const row = el("div", "row");
      const value = el("span", "value", "–");
      value.dataset["stat"] = id;
      row.append(el("span", "label", label), value);
      this.element.append(row);
      this.rows.set(id, value);
    }
    this.element.append(el("div", "label", "real-time factor over time"), this.plot.canvas, el("div", "label", "queues"), this.queues);
  }

  set(id: string, text: string): void {
    const e = this.rows.get(id);
    if (e) e.textContent = text;
  }

  showStatus(s: Status): void {
    const n = (v: number | null) => (v === null ? "–" : String(v));
    this.set("state", s.state ?? "–");
    this.set("frames", n(s.frames));
    this.set("keyframes", n(s.keyframes));
    this.set("gaussians", n(s.gaussians));
    this.set("loops", n(s.loopClosures));
    this.set("rtf", s.realTimeFactor === null ? "–" : s.realTimeFactor.toFixed(2));
    const t = s.tracking;
    this.set("tracking", t && t.frames > 0 ? `p50 ${t.latencyP50Ms.toFixed(0)} ms, p99 ${t.latencyP99Ms.toFixed(0)} ms, max ${t.latencyMaxMs.toFixed(0)} ms` : "–");
    this.set("trackingTrouble", t ? `${t.late} late, ${t.dropped} dropped, ${t.resets} resets` : "–");
    this.set("shed", t ? `level ${t.shedLevel}: ${t.optimizerIterationsShed} iterations, ${t.keyframesShed} keyframes` : "–");
    const l = s.tileLatencyMs;
    this.set("latency", l ? `p50 ${l.p50.toFixed(0)} ms, p95 ${l.p95.toFixed(0)} ms (${l.count})` : "–");
    if (s.realTimeFactor !== null) this.plot.push(s.realTimeFactor);
    this.queues.replaceChildren(
      ...s.queues.map((q) => {
        const row = el("div", "queue");
        const bar = el("div", "bar");
        bar.style.width = `${q.capacity > 0 ? Math.min(100, (100 * q.depth) / q.capacity) : 0}%`;
        row.append(el("span", "label", `${q.name} ${q.depth}/${q.capacity}`), bar);
        return row;
      }),
    );
  }
}
