#!/usr/bin/env bash
# rmgs-register on the real LiDAR pair of ../shared/data (koide3/small_gicp): the last line
# T=... against T_target_source.txt, for gaussian_gicp (ours) and gicp (PCL's), each within
# its own bound, a few times what it measures at 0.1 m voxels and 10 neighbours (ours
# 0.0012 deg / 0.014 cm, PCL's 0.0166 deg / 0.18 cm): a registration that gets worse fails
# (with 20 neighbours both are 0.41 deg off). NEIGHBOURS: try another count.
# The reference is printed to 6 digits and is not orthonormal (RᵀR = I + 1e-6): it is
# projected onto SO(3) first, and the angle is atan2 of the sine and cosine parts (acos of
# the trace against the raw reference clamped everything below ~0.09 deg to 0).
# Skips (77) without the data.
# usage: register_pair.sh BIN_DIR DATA_DIR [NEIGHBOURS]
set -euo pipefail
bin=$1
pair=$2/real/lidar_pair_small_gicp
neighbours=${3:-10}
[ -f "$pair/source.ply" ] || { echo "SKIP: $pair not found"; exit 77; }
# method  max rotation error (deg)  max translation error (cm)
bounds="gaussian_gicp 0.005 0.05
gicp 0.05 0.5"
while read -r method max_deg max_cm; do
  out=$("$bin/rmgs-register" "$pair/source.ply" "$pair/target.ply" --method "$method" \
        --voxel 0.1 --neighbors "$neighbours")
  last=$(tail -1 <<< "$out")
  [[ "$last" == T=* ]] || { echo "$out"; echo "FAIL: last line is not T=..."; exit 1; }
  python3 - "$last" "$pair/T_target_source.txt" "$method" "$max_deg" "$max_cm" <<'PY'
import math, sys


def inverse(m):  # 3x3, by cofactors
    c = [[m[(j + 1) % 3][(i + 1) % 3] * m[(j + 2) % 3][(i + 2) % 3] -
          m[(j + 1) % 3][(i + 2) % 3] * m[(j + 2) % 3][(i + 1) % 3] for j in range(3)]
         for i in range(3)]
    det = sum(m[0][k] * c[k][0] for k in range(3))
    return [[c[i][j] / det for j in range(3)] for i in range(3)]


def nearest_rotation(m):
    # The polar factor (SVD's U Vᵀ, the closest rotation) by Newton's iteration
    # M <- (M + M⁻ᵀ) / 2, quadratic from a nearly orthonormal start.
    for _ in range(8):
        inv = inverse(m)
        m = [[(m[i][j] + inv[j][i]) / 2 for j in range(3)] for i in range(3)]
    return m


def angle_deg(a, b):  # the angle of aᵀ b, by atan2: exact at small angles
    d = [[sum(a[k][i] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    s = math.hypot(d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]) / 2
    c = (d[0][0] + d[1][1] + d[2][2] - 1) / 2
    return math.degrees(math.atan2(s, c))


T = [float(x) for x in sys.argv[1][2:].split()]
ref = [[float(x) for x in l.split()] for l in open(sys.argv[2]) if l.strip()]
R = nearest_rotation([T[4 * r:4 * r + 3] for r in range(3)])
Rr = nearest_rotation([row[:3] for row in ref[:3]])
t = [T[4 * r + 3] for r in range(3)]
tr = [row[3] for row in ref[:3]]
deg = angle_deg(Rr, R)
cm = 100 * math.dist(t, tr)
method, max_deg, max_cm = sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
ok = deg <= max_deg and cm <= max_cm
print(f"{method}: rotation error {deg:.4f} deg (bound {max_deg}), translation error {cm:.3f} cm "
      f"(bound {max_cm}){'' if ok else '  FAIL'}")
sys.exit(0 if ok else 1)
PY
done <<< "$bounds"
echo "OK: both methods within their bounds"
