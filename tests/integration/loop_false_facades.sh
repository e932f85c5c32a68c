#!/usr/bin/env bash
# No false loops (issue 7): `rmgs run` (front-end poses, loop closure on) on the `facades`
# preset, two laps of a block lined with identical buildings every 6 m, where a loop
# registered against the neighbouring bay fits about as well as the true one. Every accepted
# loop's measurement (report.json loop_closure.loops[].T_from_to, the pose of `to`'s IMU in
# `from`'s) must agree with the ground truth (groundtruth.tum interpolated at the two
# stamps) within 0.1 m and 0.5 degrees; a loop outside that is WRONG and fails the test.
# A loop one bay over is 6 m off; the accepted ones measure 0.006-0.017 m / 0.02-0.06 deg
# (the bound was 0.5 m / 2 deg, which let the 0.2 m / 0.8 deg loops of the Gaussians' own
# covariances through).
# Prints the candidates tried, accepted and rejected by reason, and every accepted loop.
# With FRONTEND_YAML (the drifting front-end of bench/bench_loop.sh) the odometry drifts
# decimetres, so loops are applied, not merely found consistent: at least one must be.
# usage: loop_false_facades.sh BIN_DIR WORK_DIR [FRONTEND_YAML]
set -euo pipefail
bin=$1
work=$2
frontend=${3:-}
rm -rf "$work" && mkdir -p "$work"
start=$(date +%s)
"$bin/rmgs-sim" --preset facades --out "$work" > "$work/sim.log" 2>&1 ||
  { tail -20 "$work/sim.log"; echo "FAIL: rmgs-sim --preset facades"; exit 1; }
generated=$(date +%s)
# Explicit, whatever the default (loop_closure_config.hpp): this test is about them.
if [ -n "$frontend" ]; then cp "$frontend" "$work/loop.yaml"; else : > "$work/loop.yaml"; fi
printf 'loop:\n  in_session_loops: true\n' >> "$work/loop.yaml"
"$bin/rmgs" run "$work/facades.bag" --dataset "$work/dataset.yaml" \
  --sensors "$work/sensors.yaml" --out "$work/run" --refine-iters 10 --config "$work/loop.yaml" \
  --log-level warn > "$work/run.log" 2>&1 || { tail -20 "$work/run.log"; echo "FAIL: rmgs run"; exit 1; }
done_s=$(date +%s)
echo "generation $((generated - start)) s, rmgs run $((done_s - generated)) s"
[ -s "$work/run/report.json" ] || { echo "FAIL: $work/run/report.json missing"; exit 1; }
python3 - "$work/run/report.json" "$work/groundtruth.tum" "${frontend:+1}" <<'PY'
import bisect
import json
import math
import sys

MAX_M, MAX_DEG = 0.1, 0.5


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def ns(text):  # "sec.frac" -> integer nanoseconds, exactly
    sec, _, frac = text.partition(".")
    return int(sec) * 10**9 + int((frac + "000000000")[:9])


def qmul(a, b):  # (w, x, y, z)
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def qconj(q):
    return (q[0], -q[1], -q[2], -q[3])


def qnorm(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def qrot(q, v):
    return qmul(qmul(q, (0.0,) + tuple(v)), qconj(q))[1:]


def qangle_deg(q):
    return math.degrees(2 * math.atan2(math.sqrt(q[1]**2 + q[2]**2 + q[3]**2), abs(q[0])))


def slerp(a, b, s):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = tuple(-c for c in b), -d
    if d > 0.9995:
        return qnorm(tuple(x + s * (y - x) for x, y in zip(a, b)))
    th = math.acos(d)
    return tuple((math.sin((1 - s) * th) * x + math.sin(s * th) * y) / math.sin(th)
                 for x, y in zip(a, b))


report_path, gt_path, need_applied = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
stamps, poses = [], []  # T_world_imu: (t, q)
for line in open(gt_path):
    f = line.split()
    if len(f) != 8 or line.startswith("#"):
        continue
    stamps.append(ns(f[0]))
    t = tuple(float(v) for v in f[1:4])
    qx, qy, qz, qw = (float(v) for v in f[4:8])
    poses.append((t, qnorm((qw, qx, qy, qz))))
if len(stamps) < 2:
    fail("groundtruth.tum has fewer than two poses")


def gt_at(stamp):
    if not stamps[0] <= stamp <= stamps[-1]:
        fail("stamp %d outside the ground truth [%d, %d]" % (stamp, stamps[0], stamps[-1]))
    i = max(1, bisect.bisect_left(stamps, stamp))
    s = (stamp - stamps[i - 1]) / (stamps[i] - stamps[i - 1])
    (ta, qa), (tb, qb) = poses[i - 1], poses[i]
    return tuple(a + s * (b - a) for a, b in zip(ta, tb)), slerp(qa, qb, s)


lc = json.load(open(report_path)).get("loop_closure")
if lc is None:
    fail("report.json has no loop_closure section")
rejections = lc.get("rejections", {})
print("loop closure: events=%d candidates_tried=%d accepted=%d rejected=%d "
      "consistent_with_odometry=%d" %
      (lc["events"], lc["candidates_tried"], lc["accepted"], sum(rejections.values()),
       lc.get("consistent_with_odometry", 0)))
for reason, count in sorted(rejections.items()):
    print("  rejected %-28s %d" % (reason, count))
if lc["candidates_tried"] < 1:
    fail("no loop candidate was tried: the preset does not exercise the loop closer")

wrong = []
for loop in lc["loops"]:
    for key in ("from_stamp_ns", "to_stamp_ns", "T_from_to"):
        if key not in loop:
            fail("loop %s->%s has no %s" % (loop.get("from"), loop.get("to"), key))
    m = loop["T_from_to"]
    mt, mq = tuple(m[0:3]), qnorm(tuple(m[3:7]))
    tf, qf = gt_at(int(loop["from_stamp_ns"]))
    tt, qt = gt_at(int(loop["to_stamp_ns"]))
    # Ground-truth T_from_to = T_world_from^-1 T_world_to.
    gq = qmul(qconj(qf), qt)
    gt_t = qrot(qconj(qf), tuple(b - a for a, b in zip(tf, tt)))
    err_m = math.sqrt(sum((a - b)**2 for a, b in zip(mt, gt_t)))
    err_deg = qangle_deg(qmul(qconj(mq), gq))
    bad = err_m > MAX_M or err_deg > MAX_DEG
    print("  loop %s->%s (%.2f s apart, %.1f m): correction %.3f m %.2f deg, rmse %.3f m, "
          "error vs ground truth %.3f m %.2f deg%s" %
          (loop["from"], loop["to"], (loop["to_stamp_ns"] - loop["from_stamp_ns"]) * 1e-9,
           math.sqrt(sum(c * c for c in gt_t)), loop["correction_m"],
           loop.get("correction_deg", float("nan")), loop.get("rmse_m", float("nan")), err_m,
           err_deg, "  WRONG" if bad else ""))
    if bad:
        wrong.append(loop)
if len(lc["loops"]) != lc["accepted"]:
    fail("accepted=%d but %d loops listed" % (lc["accepted"], len(lc["loops"])))
if need_applied and lc["accepted"] < 1:
    fail("no loop was applied: with the drifting front-end the test does not exercise the gates")
if wrong:
    fail("%d of %d accepted loops are wrong (> %.1f m or > %.1f deg from the ground truth)" %
         (len(wrong), len(lc["loops"]), MAX_M, MAX_DEG))
print("no wrong loops: %d accepted, all within %.1f m and %.1f deg of the ground truth" %
      (len(lc["loops"]), MAX_M, MAX_DEG))
PY
