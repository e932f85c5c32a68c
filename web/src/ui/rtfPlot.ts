import { el } from "./dom";

const MAX_SAMPLES = 240;

/**
 * Real-time factor over time on a small canvas. A dashed line marks 1.0: above it the
 * server keeps up with the sensor, below it it falls behind.
 */
export class RtfPlot {
  readonly canvas = el("canvas", "rtf-plot");
  private readonly samples: number[] = [];

  constructor() {
    this.canvas.width = 260;
    this.canvas.height = 70;
  }

  push(rtf: number): void {
    this.samples.push(rtf);
    if (this.samples.length > MAX_SAMPLES) this.samples.shift();
    this.draw();
  }

  clear(): void {
    this.samples.length = 0;
    this.draw();
  }

  private draw(): void {
    const g = this.canvas.getContext("2d");
    if (!g) return;
    const { width: w, height: h } = this.canvas;
    g.clearRect(0, 0, w, h);
    const top = Math.max(2, ...this.samples) * 1.1;
    const y = (v: number) => h - 4 - (v / top) * (h - 8);
    g.strokeStyle = "#556";
    g.setLineDash([4, 3]);
    g.beginPath();
    g.moveTo(0, y(1));
    g.lineTo(w, y(1));
    g.stroke();
    g.setLineDash([]);
    g.fillStyle = "#889";
    g.font = "10px sans-serif";
    g.fillText("1.0", 2, y(1) - 2);
    g.fillText(top.toFixed(1), 2, 10);
    if (this.samples.length < 2) return;
    g.strokeStyle = "#6cf";
    g.lineWidth = 1.5;
    g.beginPath();
    this.samples.forEach((v, i) => {
      const x = (i / (MAX_SAMPLES - 1)) * w;
      if (i === 0) g.moveTo(x, y(v));
      else g.lineTo(x, y(v));
    });
    g.stroke();
  }
}
