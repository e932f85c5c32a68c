// The built page in headless Chromium against the mock server (test/mock): tiles arrive,
// the canvas shows the room, the page acks; a server that also sends an unknown opcode
// and a truncated tile gets both counted while the room still shows. Run with `npm run test:browser` after `npm run build`; skipped with a
// message when Chromium is not installed.
import { execFile } from "node:child_process";
import { existsSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { promisify } from "node:util";
import { afterAll, beforeAll, describe, expect, it } from "vitest";
import { startMockServer, type MockServer } from "../mock/mockServer";

const run = promisify(execFile);
const web = join(__dirname, "..", "..");
const browserScript = join(web, "..", "tests", "e2e", "viewer_browser.mjs");
const chromium = process.env["RMGS_CHROMIUM"] ?? "/usr/bin/chromium";
const out = join(tmpdir(), "rmgs-viewer-mock");
// A sparser room than the default: software WebGL is fill-rate bound on a shared machine.
const SPACING = 0.12;
const MIN_GAUSSIANS = 5000; // of the ~6700 in the room at this spacing

if (!existsSync(chromium)) {
  console.warn(`mock_viewer: skipped, no Chromium at ${chromium}`);
  describe.skip("viewer in Chromium against the mock server", () => it("needs Chromium", () => {}));
} else {
  describe("viewer in Chromium against the mock server", () => {
    let server: MockServer;
    beforeAll(async () => {
      expect(existsSync(join(web, "dist", "index.html")), "run npm run build first").toBe(true);
      server = await startMockServer({ distDir: join(web, "dist"), token: "secret", sweepSeconds: 8, spacing: SPACING });
    });
    afterAll(async () => server?.close());

    it("shows the growing room, acks tiles and reports the frame rate", async () => {
      const { stdout } = await run("node", [browserScript, "--web", web, "--url", `${server.url}/?token=secret`, "--out", out,
        "--min-tiles", "4", "--min-gaussians", String(MIN_GAUSSIANS), "--timeout-s", "60", "--fps-s", "3", "--chromium", chromium], { timeout: 170_000 });
      const last = stdout.trim().split("\n").pop()!;
      console.log(stdout);
      expect(last).toMatch(/^e2e: tiles=\d+ gaussians=\d+ fps=[\d.]+ latency_p50_ms=\d+$/);
      expect(server.acks).toBeGreaterThan(0);
    }, 180_000);

    it("counts an unknown opcode and a truncated tile and keeps rendering", async () => {
      const bad = await startMockServer({ distDir: join(web, "dist"), badFrames: true, sweepSeconds: 8, spacing: SPACING });
      try {
        // Give the sweep a second so a tile exists to truncate when the page subscribes.
        await new Promise((ok) => setTimeout(ok, 1000));
        const { stdout } = await run("node", [browserScript, "--web", web, "--url", `${bad.url}/`, "--out", `${out}-bad`,
          "--min-tiles", "4", "--min-gaussians", String(MIN_GAUSSIANS), "--timeout-s", "60", "--fps-s", "2", "--faults", "2",
          "--chromium", chromium], { timeout: 170_000 });
        expect(stdout.trim().split("\n").pop()).toMatch(/^e2e: tiles=4 /);
      } finally {
        await bad.close();
      }
    }, 180_000);
  });
}
