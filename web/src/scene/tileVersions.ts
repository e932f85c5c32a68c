import { tileKeyString, type TileKey } from "../protocol/tile";

/**
 * Highest version seen per tile key. A tile frame is decoded only when it is newer than
 * what was already accepted, so a reordered or repeated frame never replaces a newer tile.
 * `epoch` moves on each subscription so decodes still in flight for the old one are dropped.
 */
export class TileVersions {
  private readonly accepted = new Map<string, number>();
  epoch = 0;
  stale = 0;

  /** True when this header's version is newer than any accepted for its key. */
  accept(header: TileKey & { version: number }): boolean {
    const key = tileKeyString(header);
    const held = this.accepted.get(key);
    if (held !== undefined && header.version <= held) {
      this.stale++;
      return false;
    }
    this.accepted.set(key, header.version);
    return true;
  }

  /** True while `version` is still the newest accepted for the key (checked after decoding). */
  isCurrent(header: TileKey & { version: number }, epoch: number): boolean {
    return epoch === this.epoch && this.accepted.get(tileKeyString(header)) === header.version;
  }

  reset(): void {
    this.accepted.clear();
    this.epoch++;
  }
}
