/**
 * Read-only figures on `window.__rmgs` for the end-to-end test: it waits for tiles and
 * reads the frame rate and the server's tile latency from here.
 */
export interface TestHook {
  tiles: number;
  gaussians: number;
  frames: number;
  fps: number;
  faults: number;
  connected: boolean;
  subscribed: string | null;
  tileLatencyP50Ms: number | null;
  error: string;
  /** Viewer camera position and orbit target, world frame. */
  eye: number[];
  target: number[];
  meshes: number;
}

declare global {
  interface Window {
    __rmgs?: TestHook;
  }
}

export function installTestHook(): TestHook {
  const hook: TestHook = { tiles: 0, gaussians: 0, frames: 0, fps: 0, faults: 0, connected: false, subscribed: null, tileLatencyP50Ms: null, error: "", eye: [], target: [], meshes: 0 };
  window.__rmgs = hook;
  return hook;
}
