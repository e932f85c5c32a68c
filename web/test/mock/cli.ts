// `npm run mock`: the mock server on a free port, serving web/dist, until interrupted.
import { join } from "node:path";
import { startMockServer } from "./mockServer";

const token = process.env["RMGS_MOCK_TOKEN"];
const server = await startMockServer({ distDir: join(process.cwd(), "dist"), ...(token ? { token } : {}), badFrames: process.env["RMGS_MOCK_BAD_FRAMES"] === "1", spacing: Number(process.env["RMGS_MOCK_SPACING"] ?? "0.06") });
console.log(`mock listening ${server.url}`);
