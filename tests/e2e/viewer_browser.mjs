// Opens the viewer in headless Chromium (playwright-core, software GL), waits for tiles,
// checks that the canvas shows a map, saves a screenshot and measures the frame rate.
// usage: node viewer_browser.mjs --web WEB_DIR --url URL --out DIR [--min-tiles N]
//        [--min-gaussians N] [--timeout-s S] [--fps-s S] [--settle-s S] [--no-latency]
//        [--faults N] [--min-foreground F] [--min-variance V] [--chromium PATH]
// Prints `e2e: tiles=N gaussians=M fps=F latency_p50_ms=L` last; exits 1 on any failure.
import { writeFileSync, mkdirSync } from "node:fs";
import { createRequire } from "node:module";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { parseArgs } from "node:util";
import { canvasMetrics } from "./canvas_metrics.mjs";
import { decodePng } from "./png.mjs";

const { values: opt } = parseArgs({
  options: {
    web: { type: "string" }, url: { type: "string" }, out: { type: "string" },
    "min-tiles": { type: "string", default: "1" }, "min-gaussians": { type: "string", default: "1000" },
    "timeout-s": { type: "string", default: "120" }, "fps-s": { type: "string", default: "5" },
    "settle-s": { type: "string", default: "3" },
    "min-foreground": { type: "string", default: "0.05" }, "min-variance": { type: "string", default: "100" },
    "no-latency": { type: "boolean", default: false },
    faults: { type: "string", default: "0" }, // refused server frames the page must have counted
    chromium: { type: "string", default: "/usr/bin/chromium" },
  },
});
if (!opt.web || !opt.url || !opt.out) throw new Error("need --web, --url and --out");
const BACKGROUND = [0x10, 0x14, 0x18]; // web/src/scene/viewport.ts BACKGROUND

const require = createRequire(resolve(opt.web, "package.json"));
const playwright = await import(pathToFileURL(require.resolve("playwright-core")).href);
const chromium = playwright.chromium ?? playwright.default.chromium;

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
}

mkdirSync(opt.out, { recursive: true });
const logs = [];
const browser = await chromium.launch({
  executablePath: opt.chromium,
  headless: true,
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--ignore-gpu-blocklist"],
});
try {
  const page = await browser.newPage({ viewport: { width: 800, height: 500 } });
  page.on("console", (m) => logs.push(`[${m.type()}] ${m.text()}`));
  page.on("pageerror", (e) => logs.push(`[pageerror] ${e.message}`));
  await page.goto(opt.url, { waitUntil: "load" });
  const hook = () => page.evaluate(() => window.__rmgs ?? null);
  const minTiles = Number(opt["min-tiles"]), minGaussians = Number(opt["min-gaussians"]);
  const deadline = Date.now() + Number(opt["timeout-s"]) * 1000;
  let h = await hook();
  let lastReport = 0;
  while (Date.now() < deadline) {
    h = await hook();
    if (h && Date.now() - lastReport > 10_000) {
      lastReport = Date.now();
      console.log(`waiting: tiles=${h.tiles} gaussians=${h.gaussians} frames=${h.frames} connected=${h.connected} latency_p50_ms=${h.tileLatencyP50Ms}`);
    }
    if (h?.error) break;
    if (h && h.tiles >= minTiles && h.gaussians >= minGaussians && (opt["no-latency"] || h.tileLatencyP50Ms !== null)) break;
    await page.waitForTimeout(500);
  }
  if (!h) throw new Error("the page has no window.__rmgs");
  if (h.error) throw new Error(`page error: ${h.error}`);
  if (h.tiles < minTiles || h.gaussians < minGaussians) {
    throw new Error(`timed out with ${h.tiles} tiles, ${h.gaussians} Gaussians (want ${minTiles}, ${minGaussians})`);
  }
  // Let Spark sort and the newest tiles land before judging the picture.
  await page.waitForTimeout(Number(opt["settle-s"]) * 1000);
  const f0 = await hook();
  const t0 = Date.now();
  await page.waitForTimeout(Number(opt["fps-s"]) * 1000);
  const f1 = await hook();
  const fps = ((f1.frames - f0.frames) * 1000) / (Date.now() - t0);
  // Software GL renders slowly: a screenshot waits for a new frame, so allow it time.
  const shot = await page.locator(".stage canvas").screenshot({ timeout: 120_000 });
  const shotPath = join(opt.out, "viewer.png");
  writeFileSync(shotPath, shot);
  const m = canvasMetrics(decodePng(shot), BACKGROUND, 40);
  console.log(`screenshot ${shotPath}: foreground=${m.foreground.toFixed(3)} colour_variance=${m.colourVariance.toFixed(0)}`);
  if (m.foreground < Number(opt["min-foreground"])) fail(`only ${(100 * m.foreground).toFixed(1)}% of the canvas is not background`);
  if (m.colourVariance < Number(opt["min-variance"])) fail(`colour variance ${m.colourVariance.toFixed(0)} is too low: a flat picture`);
  if (!(fps > 0)) fail("no frames rendered while measuring");
  if (f1.faults !== Number(opt.faults)) fail(`${f1.faults} refused server frames, expected ${opt.faults} (see the stats panel)`);
  if (!opt["no-latency"] && f1.tileLatencyP50Ms === null) fail("no tile_latency_ms in the status");
  const lat = f1.tileLatencyP50Ms === null ? "none" : f1.tileLatencyP50Ms.toFixed(0);
  console.log(`e2e: tiles=${f1.tiles} gaussians=${f1.gaussians} fps=${fps.toFixed(1)} latency_p50_ms=${lat}`);
} catch (e) {
  fail(e instanceof Error ? e.message : String(e));
} finally {
  writeFileSync(join(opt.out, "browser.log"), logs.join("\n") + "\n");
  // A page busy in software GL can keep close() waiting; do not let that hang the test.
  await Promise.race([browser.close(), new Promise((ok) => setTimeout(ok, 10_000))]);
  process.exit(process.exitCode ?? 0);
}
