import type { Gaussian } from "../support/tileEncoder";

/**
 * A synthetic 6 m × 6 m room of flat Gaussians (floor checkerboard, coloured walls) for the
 * mock server: enough structure and colour for the browser test's pixel checks.
 */
export function room(spacing = 0.06): Gaussian[] {
  const out: Gaussian[] = [];
  const flat = Math.log(0.004);
  const wide = Math.log(spacing * 0.7);
  const push = (mean: [number, number, number], logScale: [number, number, number], rgb: [number, number, number]) =>
    out.push({ mean, logScale, quat: [1, 0, 0, 0], rgb, opacity: 0.9 });
  for (let x = -3; x < 3; x += spacing) {
    for (let y = -3; y < 3; y += spacing) {
      const check = (Math.floor(x + 3) + Math.floor(y + 3)) % 2 === 0;
      push([x, y, 0.01], [wide, wide, flat], check ? [0.85, 0.8, 0.7] : [0.3, 0.35, 0.45]);
    }
  }
  for (let s = -3; s < 3; s += spacing) {
    for (let z = 0; z < 2.5; z += spacing) {
      const t = z / 2.5;
      push([3, s, z], [flat, wide, wide], [0.9, 0.3 + 0.5 * t, 0.2]);
      push([-3, s, z], [flat, wide, wide], [0.2, 0.7, 0.3 + 0.5 * t]);
      push([s, 3, z], [wide, flat, wide], [0.3 + 0.5 * t, 0.3, 0.9]);
      push([s, -3, z], [wide, flat, wide], [0.9, 0.9, 0.2 + 0.6 * t]);
    }
  }
  return out;
}

/** The angle around the room's centre at which a Gaussian is first seen by the circling camera. */
export function revealAngle(g: Gaussian): number {
  const a = Math.atan2(g.mean[1], g.mean[0]);
  return a < 0 ? a + 2 * Math.PI : a;
}
