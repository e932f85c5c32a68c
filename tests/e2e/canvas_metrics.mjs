// How much of a screenshot is map: the fraction of pixels away from the background colour
// and the colour variance over those pixels (a blank or single-colour canvas has ~0).

/**
 * @param {{width: number, height: number, rgba: Uint8Array}} img
 * @param {[number, number, number]} background
 * @param {number} threshold per-channel distance (max over r, g, b) that counts as "not background"
 */
export function canvasMetrics(img, background, threshold = 24) {
  const n = img.width * img.height;
  let count = 0;
  const sum = [0, 0, 0], sum2 = [0, 0, 0];
  for (let i = 0; i < n; i++) {
    const r = img.rgba[4 * i], g = img.rgba[4 * i + 1], b = img.rgba[4 * i + 2];
    const d = Math.max(Math.abs(r - background[0]), Math.abs(g - background[1]), Math.abs(b - background[2]));
    if (d <= threshold) continue;
    count++;
    const c = [r, g, b];
    for (let k = 0; k < 3; k++) {
      sum[k] += c[k];
      sum2[k] += c[k] * c[k];
    }
  }
  let variance = 0;
  if (count > 0) for (let k = 0; k < 3; k++) variance += sum2[k] / count - (sum[k] / count) ** 2;
  return { foreground: count / n, colourVariance: variance / 3 };
}
