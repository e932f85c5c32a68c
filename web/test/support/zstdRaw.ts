/**
 * A zstd frame made of raw (stored) blocks (RFC 8878 §3.1.1.2): valid zstd that any
 * decoder must accept, written without a compressor because node 20 has none built in.
 * The declared content size can be overridden to build bad frames for the tests.
 */
const MAX_BLOCK = 128 * 1024;

export function zstdRawFrame(content: Uint8Array, declaredSize = content.byteLength): Uint8Array {
  const blocks = Math.max(1, Math.ceil(content.byteLength / MAX_BLOCK));
  const out = new Uint8Array(4 + 1 + 4 + blocks * 3 + content.byteLength);
  const v = new DataView(out.buffer);
  v.setUint32(0, 0xfd2fb528, true);
  v.setUint8(4, 0xa0); // FCS 4 bytes, single segment, no checksum, no dictionary
  v.setUint32(5, declaredSize, true);
  let at = 9;
  for (let b = 0; b < blocks; b++) {
    const start = b * MAX_BLOCK;
    const size = Math.min(MAX_BLOCK, content.byteLength - start);
    const last = b === blocks - 1 ? 1 : 0;
    const h = last | (0 << 1) | (size << 3); // block type 0 = raw
    out[at] = h & 0xff;
    out[at + 1] = (h >>> 8) & 0xff;
    out[at + 2] = (h >>> 16) & 0xff;
    out.set(content.subarray(start, start + size), at + 3);
    at += 3 + size;
  }
  return out;
}
