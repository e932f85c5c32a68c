import * as THREE from "three";
import { PackedSplats, SplatMesh } from "@sparkjsdev/spark";
import { tileKeyString } from "../protocol/tile";
import { SPARK_ENCODING, sparkCapacity, type PackedTile } from "../worker/sparkPacking";

type Ack = [number, number, number, number];

interface Chunk {
  origin: [number, number, number];
  tiles: Map<string, PackedTile>;
  mesh: SplatMesh | null;
  /** The rebuilt mesh while Spark initializes it; `mesh` stays on screen until then. */
  next: SplatMesh | null;
  dirty: boolean;
  pendingAcks: Ack[];
}

/**
 * The map in the scene: tiles grouped into chunks (sparkPacking.ts, CHUNK_TILES), one
 * SplatMesh per chunk. A tile's new version replaces it in its chunk, count 0 removes it;
 * the chunk's mesh is then rebuilt by concatenating its tiles' packed splats (no
 * per-splat work on the main thread) and the tiles' acks are released.
 */
export class SplatChunks {
  private readonly chunks = new Map<string, Chunk>();
  private tileCount = 0;
  private gaussianCount = 0;

  constructor(private readonly parent: THREE.Object3D) {}

  apply(tile: PackedTile): void {
    let c = this.chunks.get(tile.chunk);
    if (!c) {
      c = { origin: tile.origin, tiles: new Map(), mesh: null, next: null, dirty: false, pendingAcks: [] };
      this.chunks.set(tile.chunk, c);
    }
    const id = tileKeyString(tile);
    const old = c.tiles.get(id);
    if (old) {
      this.tileCount--;
      this.gaussianCount -= old.count;
      c.tiles.delete(id);
    }
    if (tile.count > 0) {
      c.tiles.set(id, tile);
      this.tileCount++;
      this.gaussianCount += tile.count;
    }
    c.dirty = true;
    c.pendingAcks.push([tile.kx, tile.ky, tile.kz, tile.version]);
  }

  /** Rebuilds up to `max` changed chunks; returns the acks of the tiles now on screen. */
  rebuild(max: number): Ack[] {
    const acks: Ack[] = [];
    let n = 0;
    for (const [key, c] of this.chunks) {
      if (!c.dirty) continue;
      if (n++ >= max) break;
      this.build(key, c);
      acks.push(...c.pendingAcks);
      c.pendingAcks = [];
    }
    return acks;
  }

  clear(): void {
    for (const c of this.chunks.values()) this.dropMesh(c);
    this.chunks.clear();
    this.tileCount = 0;
    this.gaussianCount = 0;
  }

  tiles(): number {
    return this.tileCount;
  }

  gaussians(): number {
    return this.gaussianCount;
  }

  meshes(): number {
    let n = 0;
    for (const c of this.chunks.values()) if (c.mesh) n++;
    return n;
  }

  /**
   * Where most of the map is, to frame the camera on a stored map: per axis the 5th to
   * 95th percentile of tile centres weighted by their Gaussians. Plain bounds would be set
   * by a few far LiDAR returns hundreds of metres out.
   */
  bulk(): THREE.Box3 {
    const tiles: PackedTile[] = [];
    let total = 0;
    for (const c of this.chunks.values()) for (const t of c.tiles.values()) { tiles.push(t); total += t.count; }
    const box = new THREE.Box3();
    if (total === 0) return box;
    for (let a = 0; a < 3; a++) {
      const mid = (t: PackedTile) => (t.boxMin[a]! + t.boxMax[a]!) / 2;
      tiles.sort((p, q) => mid(p) - mid(q));
      let acc = 0, lo = mid(tiles[0]!), hi = mid(tiles[tiles.length - 1]!);
      let loSet = false;
      for (const t of tiles) {
        acc += t.count;
        if (!loSet && acc >= 0.05 * total) { lo = t.boxMin[a]!; loSet = true; }
        if (acc >= 0.95 * total) { hi = t.boxMax[a]!; break; }
      }
      box.min.setComponent(a, lo);
      box.max.setComponent(a, hi);
    }
    return box;
  }

  private build(key: string, c: Chunk): void {
    c.dirty = false;
    let total = 0;
    let withSh1 = false;
    for (const t of c.tiles.values()) {
      total += t.count;
      if (t.sh1) withSh1 = true;
    }
    if (total === 0) {
      this.dropMesh(c);
      this.chunks.delete(key);
      return;
    }
    const cap = sparkCapacity(total);
    const packed = new Uint32Array(cap * 4);
    const sh1 = withSh1 ? new Uint32Array(cap * 2) : null;
    let at = 0;
    for (const t of c.tiles.values()) {
      packed.set(t.packed, at * 4);
      if (sh1 && t.sh1) sh1.set(t.sh1, at * 2); // a tile without SH 1 keeps zeros: no view dependence
      at += t.count;
    }
    const splats = new PackedSplats({ packedArray: packed, numSplats: total, extra: sh1 ? { sh1 } : {}, splatEncoding: SPARK_ENCODING });
    const mesh = new SplatMesh({ packedSplats: splats });
    mesh.position.set(...c.origin);
    // A live map changes every chunk every publish tick: dropping the shown mesh before its
    // replacement is ready would leave the chunk blank whenever rebuilds outpace Spark
    // (software GL), so the old one stays until the new one is initialized.
    if (c.next) this.disposeMesh(c.next);
    c.next = mesh;
    this.parent.add(mesh);
    mesh.visible = false;
    const swap = () => {
      if (c.next !== mesh) return;  // replaced again (or dropped) meanwhile
      c.next = null;
      mesh.visible = true;
      if (c.mesh) this.disposeMesh(c.mesh);
      c.mesh = mesh;
    };
    if (mesh.isInitialized) swap();
    else void mesh.initialized.then(swap, swap);
  }

  private dropMesh(c: Chunk): void {
    if (c.next) this.disposeMesh(c.next);
    if (c.mesh) this.disposeMesh(c.mesh);
    c.next = null;
    c.mesh = null;
  }

  private disposeMesh(mesh: SplatMesh): void {
    this.parent.remove(mesh);
    mesh.dispose();
  }
}
