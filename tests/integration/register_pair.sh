#!/usr/bin/env bash
# rmgs-register on the real LiDAR pair of ../shared/data (koide3/small_gicp): the last line
# T=... against T_target_source.txt within 0.05 degrees and 2 cm, for gaussian_gicp (ours)
# and gicp (PCL's). Skips (77) without the data.
# usage: register_pair.sh BIN_DIR DATA_DIR
set -euo pipefail
bin=$1
pair=$2/real/lidar_pair_small_gicp
[ -f "$pair/source.ply" ] || { echo "SKIP: $pair not found"; exit 77; }
for method in gaussian_gicp gicp; do
  out=$("$bin/rmgs-register" "$pair/source.ply" "$pair/target.ply" --method "$method" \
        --voxel 0.1 --neighbors 10)
  last=$(tail -1 <<< "$out")
  [[ "$last" == T=* ]] || { echo "$out"; echo "FAIL: last line is not T=..."; exit 1; }
  python3 - "$last" "$pair/T_target_source.txt" "$method" <<'PY'
import math, sys
T = [float(x) for x in sys.argv[1][2:].split()]
R = [[T[4 * r + c] for c in range(3)] for r in range(3)]
t = [T[4 * r + 3] for r in range(3)]
ref = [[float(x) for x in l.split()] for l in open(sys.argv[2]) if l.strip()]
Rr = [row[:3] for row in ref[:3]]
tr = [row[3] for row in ref[:3]]
# Angle of R_ref^T R.
tr_ = sum(Rr[k][i] * R[k][i] for i in range(3) for k in range(3))
deg = math.degrees(math.acos(max(-1.0, min(1.0, (tr_ - 1) / 2))))
cm = 100 * math.sqrt(sum((a - b) ** 2 for a, b in zip(t, tr)))
print(f"{sys.argv[3]}: rotation error {deg:.4f} deg, translation error {cm:.2f} cm")
sys.exit(0 if deg <= 0.05 and cm <= 2.0 else 1)
PY
done
echo "OK: both methods within 0.05 deg and 2 cm"
