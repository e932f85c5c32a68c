import * as THREE from "three";
import { Connection, socketUrl } from "./net/connection";
import { pageLink, type Route } from "./net/route";
import { resolveTarget, type Resolved } from "./net/targetResolver";
import { FaultCounter, ProtocolError } from "./protocol/errors";
import { parseStatus } from "./protocol/status";
import { parseTrajectory } from "./protocol/trajectory";
import { SplatChunks } from "./scene/splatChunks";
import { TileFeed } from "./scene/tileFeed";
import { TrajectoryView } from "./scene/trajectoryView";
import { Viewport } from "./scene/viewport";
import type { TestHook } from "./testHook";
import { Banner } from "./ui/banner";
import { el } from "./ui/dom";
import { StatsPanel } from "./ui/statsPanel";
import { TileDecoder } from "./worker/tileDecoder";

const DEFAULT_POLL_MS = 2000;
const KEYFRAME_MARGIN_M = 8;

async function waitForTarget(route: Route, banner: Banner): Promise<Resolved> {
  for (;;) {
    const r = await resolveTarget(route.target, route.token);
    if (r) return r;
    banner.notice("No live session and no stored map yet; waiting…");
    await new Promise((ok) => setTimeout(ok, DEFAULT_POLL_MS));
  }
}

/** The live (or stored-map) view: splats, trajectory, camera, statistics, errors. */
export async function showLive(root: HTMLElement, route: Route, hook: TestHook): Promise<void> {
  const banner = new Banner();
  const panel = new StatsPanel();
  const stage = el("div", "stage");
  const toolbar = el("div", "toolbar");
  const modeButton = el("button", "", "free camera");
  const listLink = el("a", "", "sessions & maps");
  listLink.href = pageLink({ list: "" }, route.token);
  toolbar.append(modeButton, listLink);
  root.replaceChildren(stage, panel.element, toolbar, banner.element);

  let target: Resolved;
  try {
    target = await waitForTarget(route, banner);
  } catch (e) {
    const message = e instanceof Error ? e.message : String(e);
    banner.error(message);
    hook.error = message;
    return;
  }
  banner.clear();
  panel.set("target", `${target.kind} ${target.id}`);

  const viewport = new Viewport(stage);
  const rig = viewport.rig;
  rig.onModeChange = (mode) => {
    modeButton.textContent = mode === "follow" ? "free camera" : "follow camera";
  };
  rig.setMode("free");
  modeButton.onclick = () => rig.setMode(rig.mode === "follow" ? "free" : "follow");

  const tiles = new SplatChunks(viewport.scene);
  const path = new TrajectoryView();
  viewport.scene.add(path.group);
  const faults = new FaultCounter();
  const feed = new TileFeed(new TileDecoder(), tiles, faults);
  let hasPose = false;
  const keyframeBox = new THREE.Box3();
  let connection: Connection | null = null;

  const fault = (e: unknown) => faults.record(e instanceof ProtocolError ? e : new ProtocolError("bad_message", String(e)));

  connection = new Connection(socketUrl(window.location, route.token), { kind: target.kind, id: target.id }, {
    onControl(m) {
      if (m.type === "subscribed") {
        feed.reset();
        path.clear();
        panel.plot.clear();
        hasPose = false;
        hook.subscribed = m.session ?? m.map;
        if (m.live) rig.setMode("follow");
        banner.clear();
      } else if (m.type === "error") {
        banner.error(`server: ${m.message}`);
        hook.error = m.message;
      }
    },
    onTile: (frame) => feed.push(frame),
    onTrajectory(frame) {
      try {
        const t = parseTrajectory(frame);
        path.update(t);
        keyframeBox.makeEmpty();
        for (const k of t.keyframes) keyframeBox.expandByPoint(new THREE.Vector3(...k.t));
        if (t.current) {
          rig.follow(t.current);
          hasPose = true;
        }
      } catch (e) {
        fault(e);
      }
    },
    onStatus(frame) {
      try {
        const s = parseStatus(frame);
        panel.showStatus(s);
        hook.tileLatencyP50Ms = s.tileLatencyMs?.p50 ?? null;
      } catch (e) {
        fault(e);
      }
    },
    onFault: fault,
    onState(connected, retryInMs) {
      hook.connected = connected;
      if (connected) banner.clear();
      else banner.error(`connection lost; reconnecting in ${((retryInMs ?? 0) / 1000).toFixed(1)} s`);
    },
  });

  let lastPanelUpdate = 0;
  let lastFraming = 0;
  viewport.onBeforeRender(() => {
    feed.applyReady();
    connection?.ack(feed.takeAcks());
    // A stored map has no current pose: frame where its keyframes were (plus the range the
    // sensor saw), else the bulk of its Gaussians; at most twice a second.
    if (!hasPose && tiles.tiles() > 0 && performance.now() - lastFraming > 500) {
      lastFraming = performance.now();
      rig.frameUnlessMoved(keyframeBox.isEmpty() ? tiles.bulk() : keyframeBox.clone().expandByScalar(KEYFRAME_MARGIN_M));
    }
    const now = performance.now();
    hook.tiles = tiles.tiles();
    hook.gaussians = tiles.gaussians();
    hook.frames = viewport.frames;
    hook.fps = viewport.fps;
    hook.faults = faults.total();
    hook.meshes = tiles.meshes();
    viewport.grid.visible = tiles.gaussians() === 0;
    hook.eye = rig.camera.position.toArray();
    hook.target = rig.orbit.target.toArray();
    if (now - lastPanelUpdate > 500) {
      lastPanelUpdate = now;
      panel.set("tiles", `${tiles.tiles()} in ${tiles.meshes()} meshes, ${tiles.gaussians()} G.`);
      panel.set("fps", viewport.fps.toFixed(1));
      panel.set("faults", faults.summary());
    }
  });
  viewport.start();
  connection.open();
}
