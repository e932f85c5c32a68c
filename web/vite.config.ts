import { defineConfig } from "vite";

export default defineConfig({
  base: "/",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    target: "es2022",
    // Spark carries its WASM sorter inline; the bundle is large by nature, not by accident.
    chunkSizeWarningLimit: 4096,
  },
  worker: { format: "es" },
});
