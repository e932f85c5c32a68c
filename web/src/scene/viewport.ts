import * as THREE from "three";
import { SparkRenderer } from "@sparkjsdev/spark";
import { CameraRig } from "./cameraRig";

export const BACKGROUND = 0x101418;

/**
 * True on a software rasterizer (SwiftShader, llvmpipe): splatting is fill-rate bound
 * there, so the view renders at a lower resolution to stay interactive.
 */
function softwareGl(gl: WebGL2RenderingContext): boolean {
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
  return /swiftshader|llvmpipe|software/i.test(name);
}

/** Renderer, scene and render loop; counts rendered frames for the frame-rate figure. */
export class Viewport {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly rig: CameraRig;
  readonly software: boolean;
  /** A floor reference while the map is empty; hidden once splats show the floor itself. */
  readonly grid: THREE.GridHelper;
  frames = 0;
  fps = 0;
  private fpsWindowStart = performance.now();
  private fpsWindowFrames = 0;
  private readonly beforeRender: Array<() => void> = [];

  constructor(private readonly container: HTMLElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: false });
    this.software = softwareGl(this.renderer.getContext() as WebGL2RenderingContext);
    this.renderer.setPixelRatio(this.software ? 0.5 : Math.min(window.devicePixelRatio, 2));
    this.renderer.setClearColor(BACKGROUND);
    container.appendChild(this.renderer.domElement);
    this.scene.add(new SparkRenderer({ renderer: this.renderer }));
    this.rig = new CameraRig(this.renderer.domElement);
    this.grid = new THREE.GridHelper(40, 40, 0x2a3038, 0x1c2026);
    this.grid.rotation.x = Math.PI / 2; // GridHelper lies in x-z; the world floor is x-y
    this.scene.add(this.grid);
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  /** Runs `fn` before each render, e.g. to flush tile acks once per frame. */
  onBeforeRender(fn: () => void): void {
    this.beforeRender.push(fn);
  }

  start(): void {
    this.renderer.setAnimationLoop(() => this.frame());
  }

  private lastFrameMs = performance.now();

  private frame(): void {
    for (const fn of this.beforeRender) fn();
    const now0 = performance.now();
    this.rig.update((now0 - this.lastFrameMs) / 1000);
    this.lastFrameMs = now0;
    this.renderer.render(this.scene, this.rig.camera);
    this.frames++;
    this.fpsWindowFrames++;
    const now = performance.now();
    if (now - this.fpsWindowStart >= 1000) {
      this.fps = (this.fpsWindowFrames * 1000) / (now - this.fpsWindowStart);
      this.fpsWindowStart = now;
      this.fpsWindowFrames = 0;
    }
  }

  private resize(): void {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    this.renderer.setSize(w, h);
    this.rig.resize(w, h);
  }
}
