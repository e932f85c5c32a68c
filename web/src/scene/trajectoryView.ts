import * as THREE from "three";
import type { CameraModel, Pose, Trajectory } from "../protocol/trajectory";

const FRUSTUM_DEPTH_M = 0.6;
/** Used until the server sends the camera model: a 640x480 camera with a 60° horizontal FOV. */
const FALLBACK_CAMERA: CameraModel = { width: 640, height: 480, fx: 554, fy: 554 };

export function poseMatrix(p: Pose): THREE.Matrix4 {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...p.t), new THREE.Quaternion(...p.q), new THREE.Vector3(1, 1, 1));
  return m;
}

/** Keyframe path as a line and the current camera as a wireframe frustum (OpenCV axes). */
export class TrajectoryView {
  readonly group = new THREE.Group();
  private readonly path: THREE.Line;
  private readonly frustum: THREE.LineSegments;
  private camera: CameraModel = FALLBACK_CAMERA;

  constructor() {
    this.path = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0xffb000 }));
    this.frustum = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x40e0ff }));
    this.frustum.matrixAutoUpdate = false;
    this.frustum.visible = false;
    this.group.add(this.path, this.frustum);
  }

  update(t: Trajectory): void {
    const pts = new Float32Array(t.keyframes.length * 3 + (t.current ? 3 : 0));
    t.keyframes.forEach((k, i) => pts.set(k.t, 3 * i));
    if (t.current) pts.set(t.current.t, 3 * t.keyframes.length); // the path ends at the camera
    this.path.geometry.dispose();
    this.path.geometry = new THREE.BufferGeometry();
    this.path.geometry.setAttribute("position", new THREE.BufferAttribute(pts, 3));
    if (t.camera) this.camera = t.camera;
    if (t.current) {
      this.setFrustum(this.camera);
      this.frustum.matrix.copy(poseMatrix(t.current));
      this.frustum.visible = true;
    } else {
      this.frustum.visible = false;
    }
  }

  clear(): void {
    this.path.geometry.dispose();
    this.path.geometry = new THREE.BufferGeometry();
    this.frustum.visible = false;
  }

  private setFrustum(c: CameraModel): void {
    const d = FRUSTUM_DEPTH_M;
    const hx = ((c.width / 2) / c.fx) * d;
    const hy = ((c.height / 2) / c.fy) * d;
    // Camera frame: x right, y down, z forward.
    const o = [0, 0, 0];
    const corners = [[-hx, -hy, d], [hx, -hy, d], [hx, hy, d], [-hx, hy, d]];
    const seg: number[] = [];
    for (let i = 0; i < 4; i++) {
      seg.push(...o, ...corners[i]!);
      seg.push(...corners[i]!, ...corners[(i + 1) % 4]!);
    }
    // A small tick on the top edge tells up from down.
    seg.push(-hx * 0.3, -hy, d, 0, -hy * 1.4, d, 0, -hy * 1.4, d, hx * 0.3, -hy, d);
    this.frustum.geometry.dispose();
    this.frustum.geometry = new THREE.BufferGeometry();
    this.frustum.geometry.setAttribute("position", new THREE.Float32BufferAttribute(seg, 3));
  }
}
