/** Reconnect delays: doubling from 0.5 s up to 10 s, back to the start once connected. */
export class Backoff {
  private attempt = 0;
  constructor(private readonly firstMs = 500, private readonly maxMs = 10_000) {}

  next(): number {
    const d = Math.min(this.maxMs, this.firstMs * 2 ** this.attempt);
    this.attempt = Math.min(this.attempt + 1, 30);
    return d;
  }

  reset(): void {
    this.attempt = 0;
  }
}
