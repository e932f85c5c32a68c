import { defineConfig } from "vitest/config";

// Browser tests against the mock server: slow (software GL), so not part of `npm test`.
export default defineConfig({
  test: {
    include: ["test/browser/**/*.test.ts"],
    environment: "node",
    testTimeout: 180_000,
    hookTimeout: 60_000,
  },
});
