// The rotation angle (radians) between two w, x, y, z quaternions of any norm and sign:
// 2 atan2(|v|, |w|) of a* ⊗ b, which is exact at small angles and needs no normalization.
// 2 acos of a dot product resolves nothing below ~1e-3 rad with float32 or JSON inputs that
// are not exactly unit, and its clamp at 1 reads those errors as 0.
export function quaternionAngle(a: readonly number[], b: readonly number[]): number {
  const [aw, ax, ay, az] = a as [number, number, number, number];
  const [bw, bx, by, bz] = b as [number, number, number, number];
  const w = aw * bw + ax * bx + ay * by + az * bz;
  const x = aw * bx - bw * ax - (ay * bz - az * by);
  const y = aw * by - bw * ay - (az * bx - ax * bz);
  const z = aw * bz - bw * az - (ax * by - ay * bx);
  return 2 * Math.atan2(Math.hypot(x, y, z), Math.abs(w));
}
