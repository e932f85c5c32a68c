// Opens a viewer page and checks that it shows a text: the error banner of a bad token or
// an unknown session, or an id in the session/map list.
// usage: node viewer_text.mjs --web WEB_DIR --url URL --expect TEXT [--selector CSS]
//        [--chromium PATH]   (selector default: the error banner)
import { createRequire } from "node:module";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { parseArgs } from "node:util";

const { values: opt } = parseArgs({
  options: {
    web: { type: "string" }, url: { type: "string" }, expect: { type: "string" },
    selector: { type: "string", default: ".banner.error" }, chromium: { type: "string", default: "/usr/bin/chromium" },
  },
});
if (!opt.web || !opt.url || !opt.expect) throw new Error("need --web, --url and --expect");
const require = createRequire(resolve(opt.web, "package.json"));
const playwright = await import(pathToFileURL(require.resolve("playwright-core")).href);
const chromium = playwright.chromium ?? playwright.default.chromium;
const browser = await chromium.launch({ executablePath: opt.chromium, headless: true, args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"] });
try {
  const page = await browser.newPage({ viewport: { width: 640, height: 400 } });
  await page.goto(opt.url, { waitUntil: "load" });
  const hit = page.locator(opt.selector).filter({ hasText: opt.expect }).first();
  await hit.waitFor({ timeout: 30_000 });
  console.log(`page shows: ${(await hit.textContent())?.slice(0, 200)}`);
} catch (e) {
  console.error(`FAIL: no "${opt.expect}" in ${opt.selector} (${e instanceof Error ? e.message.split("\n")[0] : String(e)})`);
  process.exitCode = 1;
} finally {
  // A page busy in software GL can keep close() waiting; do not let that hang the test.
  await Promise.race([browser.close(), new Promise((ok) => setTimeout(ok, 10_000))]);
  process.exit(process.exitCode ?? 0);
}
