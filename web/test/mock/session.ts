import * as THREE from "three";
import { encodeTileFrame, type Gaussian } from "../support/tileEncoder";
import { revealAngle, room } from "./room";

const TILE_SIZE = 8;

/** A pose as the trajectory frame carries it: tx ty tz qx qy qz qw. */
export type PoseArray = [number, number, number, number, number, number, number];

/** The camera circling the room at angle θ, looking outward (OpenCV axes: y down, z forward). */
export function circlePose(theta: number): PoseArray {
  const f = new THREE.Vector3(Math.cos(theta), Math.sin(theta), 0);
  const d = new THREE.Vector3(0, 0, -1);
  const r = new THREE.Vector3().crossVectors(d, f);
  const q = new THREE.Quaternion().setFromRotationMatrix(new THREE.Matrix4().makeBasis(r, d, f));
  return [1.2 * Math.cos(theta), 1.2 * Math.sin(theta), 1.2, q.x, q.y, q.z, q.w];
}

/**
 * A mock mapping session: the room's Gaussians appear as the camera sweeps around it, so
 * tiles grow and their versions move, as the real server's do.
 */
export class MockSession {
  private readonly all: Array<Gaussian & { angle: number; key: string }>;
  private readonly tiles = new Map<string, { key: [number, number, number]; version: number; gaussians: Gaussian[]; changedAt: number }>();
  theta = 0;
  frames = 0;
  keyframes: PoseArray[] = [];

  constructor(readonly id: string, readonly live: boolean, spacing = 0.06) {
    this.all = room(spacing)
      .map((g) => {
        const k = g.mean.map((m) => Math.floor(m / TILE_SIZE)) as [number, number, number];
        return { ...g, angle: revealAngle(g), key: k.join(",") };
      })
      .sort((a, b) => a.angle - b.angle);
    if (!live) this.advanceTo(2 * Math.PI + 1e-9);
  }

  /** Moves the camera to θ (radians, up to 2π) and reveals what it has seen. */
  advanceTo(theta: number): void {
    const now = Date.now();
    const prev = this.theta;
    this.theta = Math.min(theta, 2 * Math.PI + 1e-9);
    const changed = new Set<string>();
    for (const g of this.all) {
      if (g.angle < prev || g.angle >= this.theta) continue;
      let t = this.tiles.get(g.key);
      if (!t) {
        t = { key: g.key.split(",").map(Number) as [number, number, number], version: 0, gaussians: [], changedAt: now };
        this.tiles.set(g.key, t);
      }
      t.gaussians.push(g);
      changed.add(g.key);
    }
    for (const k of changed) {
      const t = this.tiles.get(k)!;
      t.version++;
      t.changedAt = now;
    }
    this.frames++;
    if (this.frames % 5 === 0) this.keyframes.push(circlePose(this.theta));
  }

  tileVersions(): Map<string, number> {
    return new Map([...this.tiles].map(([k, t]) => [k, t.version]));
  }

  changedAt(key: string): number {
    return this.tiles.get(key)?.changedAt ?? Date.now();
  }

  tileFrame(key: string): Uint8Array {
    const t = this.tiles.get(key)!;
    return encodeTileFrame({ key: t.key, version: t.version, size: TILE_SIZE, gaussians: t.gaussians, sh1: false });
  }

  gaussians(): number {
    let n = 0;
    for (const t of this.tiles.values()) n += t.gaussians.length;
    return n;
  }

  trajectoryFrame(): Uint8Array {
    const current = this.live ? circlePose(this.theta) : null;
    const k = this.keyframes.length;
    const bytes = new Uint8Array(8 + 28 * k + (current ? 28 : 0) + 16);
    const v = new DataView(bytes.buffer);
    v.setUint8(0, 0x02);
    v.setUint8(1, (current ? 1 : 0) | 2);
    v.setUint32(4, k, true);
    let at = 8;
    for (const p of [...this.keyframes, ...(current ? [current] : [])]) for (const x of p) { v.setFloat32(at, x, true); at += 4; }
    for (const x of [640, 480, 525, 525]) { v.setFloat32(at, x, true); at += 4; }
    return bytes;
  }
}
