import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import type { Pose } from "../protocol/trajectory";

export type CameraMode = "follow" | "free";

const FOLLOW_BACK_M = 3.0;
const FOLLOW_UP_M = 1.5;
const FOLLOW_AHEAD_M = 2.0;
/** Time constant of the follow camera's approach (s): smooths the jumps of 10 Hz poses, in
 *  seconds rather than frames so a slow (software GL) frame rate does not make it lag. */
const FOLLOW_TAU_S = 0.3;

/**
 * The viewer camera: either trails the SLAM camera (follow) or orbits freely. The world is
 * z-up, so the three.js camera's up is +z rather than the default +y.
 */
export class CameraRig {
  readonly camera: THREE.PerspectiveCamera;
  readonly orbit: OrbitControls;
  mode: CameraMode = "free";
  private readonly eyeGoal = new THREE.Vector3();
  private readonly lookGoal = new THREE.Vector3();
  private hasGoal = false;
  private userMoved = false;
  private readonly framedBox = new THREE.Box3();

  constructor(dom: HTMLElement) {
    this.camera = new THREE.PerspectiveCamera(60, 1, 0.05, 2000);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-6, -6, 5);
    this.orbit = new OrbitControls(this.camera, dom);
    this.orbit.enableDamping = true;
    // Any drag by the user means they want to look around themselves.
    this.orbit.addEventListener("start", () => {
      this.userMoved = true;
      if (this.mode === "follow") this.setMode("free");
    });
    this.onModeChange = () => {};
  }

  onModeChange: (mode: CameraMode) => void;

  setMode(mode: CameraMode): void {
    this.mode = mode;
    this.onModeChange(mode);
  }

  /** Called with each trajectory: the SLAM camera's pose T_world_camera. */
  follow(pose: Pose): void {
    const q = new THREE.Quaternion(...pose.q);
    const forward = new THREE.Vector3(0, 0, 1).applyQuaternion(q);
    forward.z = 0; // trail in the horizontal plane so a pitching camera does not dive the view
    if (forward.lengthSq() < 1e-6) forward.set(1, 0, 0);
    forward.normalize();
    const t = new THREE.Vector3(...pose.t);
    this.eyeGoal.copy(t).addScaledVector(forward, -FOLLOW_BACK_M).add(new THREE.Vector3(0, 0, FOLLOW_UP_M));
    this.lookGoal.copy(t).addScaledVector(forward, FOLLOW_AHEAD_M);
    if (!this.hasGoal) {
      this.camera.position.copy(this.eyeGoal);
      this.orbit.target.copy(this.lookGoal);
    }
    this.hasGoal = true;
  }

  /** Frames the map's box (a stored map without a current pose) until the user moves the view. */
  frameUnlessMoved(box: THREE.Box3): void {
    if (this.userMoved || box.isEmpty() || box.equals(this.framedBox)) return;
    this.framedBox.copy(box);
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1);
    this.orbit.target.copy(centre);
    this.camera.position.copy(centre).add(new THREE.Vector3(-0.8, -0.8, 0.7).normalize().multiplyScalar(radius * 1.6));
  }

  resize(width: number, height: number): void {
    this.camera.aspect = width / Math.max(1, height);
    this.camera.updateProjectionMatrix();
  }

  update(dtS: number): void {
    if (this.mode === "follow" && this.hasGoal) {
      const a = 1 - Math.exp(-Math.max(0, dtS) / FOLLOW_TAU_S);
      this.camera.position.lerp(this.eyeGoal, a);
      this.orbit.target.lerp(this.lookGoal, a);
      this.camera.lookAt(this.orbit.target);
    } else {
      this.orbit.update();
    }
  }
}
