import { ProtocolError } from "./errors";
import { OP_TRAJECTORY } from "./opcodes";

/** A camera pose T_world_camera: translation and unit quaternion (x, y, z, w). */
export interface Pose {
  t: [number, number, number];
  q: [number, number, number, number];
}

export interface CameraModel {
  width: number;
  height: number;
  fx: number;
  fy: number;
}

export interface Trajectory {
  keyframes: Pose[];
  current: Pose | null;
  camera: CameraModel | null;
}

const POSE_BYTES = 28;
const CAMERA_BYTES = 16;
const TRAJECTORY_HEADER_BYTES = 8;

/** Parses a 0x02 frame (PROTOCOL.md, "0x02 trajectory"); the length must match exactly. */
export function parseTrajectory(frame: Uint8Array): Trajectory {
  if (frame.byteLength < TRAJECTORY_HEADER_BYTES) {
    throw new ProtocolError("short_frame", `trajectory frame of ${frame.byteLength} bytes`);
  }
  const v = new DataView(frame.buffer, frame.byteOffset, frame.byteLength);
  if (v.getUint8(0) !== OP_TRAJECTORY) throw new ProtocolError("bad_opcode", `trajectory frame with opcode ${v.getUint8(0)}`);
  const flags = v.getUint8(1);
  const k = v.getUint32(4, true);
  const hasCurrent = (flags & 1) !== 0;
  const hasCamera = (flags & 2) !== 0;
  const expected = TRAJECTORY_HEADER_BYTES + POSE_BYTES * k + (hasCurrent ? POSE_BYTES : 0) + (hasCamera ? CAMERA_BYTES : 0);
  if (frame.byteLength !== expected) {
    throw new ProtocolError("size_mismatch", `trajectory of ${k} poses: ${frame.byteLength} bytes, expected ${expected}`);
  }
  let at = TRAJECTORY_HEADER_BYTES;
  const f = (): number => {
    const x = v.getFloat32(at, true);
    at += 4;
    if (!Number.isFinite(x)) throw new ProtocolError("bad_payload", "trajectory value is not finite");
    return x;
  };
  const pose = (): Pose => ({ t: [f(), f(), f()], q: [f(), f(), f(), f()] });
  const keyframes: Pose[] = [];
  for (let i = 0; i < k; i++) keyframes.push(pose());
  const current = hasCurrent ? pose() : null;
  let camera: CameraModel | null = null;
  if (hasCamera) {
    camera = { width: f(), height: f(), fx: f(), fy: f() };
    if (!(camera.width > 0 && camera.height > 0 && camera.fx > 0 && camera.fy > 0)) {
      throw new ProtocolError("bad_payload", "trajectory camera model is not positive");
    }
  }
  return { keyframes, current, camera };
}
