#!/usr/bin/env bash
# The paper's Tables I-III (PAPER.md "Evaluation") on our data: every preset through
# `rmgs run` with the full system (front-end poses, cascaded initialization, loop closure
# within the session and across none), then
#   Table I:   held-out PSNR, SSIM, LPIPS (with --lpips-model), real-time factor
#   Table II:  ATE RMSE of the odometry as mapped (trajectory_odometry.tum) beside the full
#              system's (trajectory.tum, every loop correction applied)
#   Table III: ablation on --ablation-presets: w/o voxel-PCA & FFM (--init points), w/o FFM,
#              w/o voxel-PCA, w/o loop closure, full
# Real-time factor = (live + refinement wall time) / sensor stream duration, as the paper's
# total runtime over stream duration without our evaluation renders. The default --rate 1
# streams at the recorded rate, as a robot would (the optimizer gets the stream's time).
# RMGS ships no feed-forward model weights: without `mapping: ffm: model_path:` in --config
# the FFM branch never applies, so "w/o FFM" and "full" are the same configuration (the
# table says so).
# A run whose report is newer than the rmgs binary and the --config file is reused (so an
# interrupted run resumes); --fresh runs everything again.
# usage: bench/paper_tables.sh [--presets LIST] [--ablation-presets LIST] [--rate R|max]
#          [--refine-iters N] [--config F.yaml] [--lpips-model F.onnx] [--data DIR]
#          [--bin DIR] [--out DIR] [--fresh]
set -euo pipefail
presets=small_loop,campus_loop,long_drive,corridor,facades
ablation=small_loop,campus_loop
rate=1
refine=0
config=
lpips=
data=data
bin=build/bin
out=build/paper_tables
fresh=0
while [ $# -gt 0 ]; do
  case $1 in
    --presets) presets=$2; shift 2 ;;
    --ablation-presets) ablation=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --refine-iters) refine=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --lpips-model) lpips=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --fresh) fresh=1; shift ;;
    -h|--help) sed -n 2,22p "$0"; exit 0 ;;
    *) echo "paper_tables.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for t in rmgs-sim rmgs rmgs-eval; do
  [ -x "$bin/$t" ] || { echo "paper_tables.sh: $bin/$t not built" >&2; exit 1; }
done
[ -z "$config" ] || [ -s "$config" ] || { echo "paper_tables.sh: no config $config" >&2; exit 1; }
[ -z "$lpips" ] || [ -s "$lpips" ] || { echo "paper_tables.sh: no model $lpips" >&2; exit 1; }
mkdir -p "$out"

. "$(dirname "$0")/preset_data.sh"

# run PRESET VARIANT INIT LOOP(on|off): one `rmgs run` into $out/PRESET-VARIANT
run() {
  local p=$1 v=$2 init=$3 loop=$4 dir=$data/$1 cfg=$out/$1-$2.yaml
  local rep=$out/$p-$v/report.json
  if [ "$fresh" = 0 ] && [ -s "$rep" ] && [ "$rep" -nt "$bin/rmgs" ] &&
     { [ -z "$config" ] || [ "$rep" -nt "$config" ]; }; then
    return 0  # this configuration ran already with this build
  fi
  if [ -n "$config" ]; then cp "$config" "$cfg"; else : > "$cfg"; fi
  if [ "$loop" = on ]; then  # explicit, whatever the default (loop_closure_config.hpp)
    printf 'loop:\n  in_session_loops: true\n' >> "$cfg"
  else
    printf 'loop:\n  enabled: false\n' >> "$cfg"
  fi
  local extra=()
  [ "$refine" = 0 ] || extra+=(--refine-iters "$refine")
  [ -z "$lpips" ] || extra+=(--lpips-model "$lpips")
  echo "running $p ($v) at rate $rate" >&2
  "$bin/rmgs" run "$dir/$p.bag" --dataset "$dir/dataset.yaml" --sensors "$dir/sensors.yaml" \
    --out "$out/$p-$v" --init "$init" --rate "$rate" --config "$cfg" "${extra[@]}" \
    > "$out/$p-$v.log" 2>&1 ||
    { tail -5 "$out/$p-$v.log" >&2; echo "paper_tables.sh: $p ($v) failed" >&2; exit 1; }
}

ate() { ate_m "$bin" "$1" "$2"; }  # ate GT EST: metres (preset_data.sh)

IFS=, read -r -a list <<< "$presets"
IFS=, read -r -a abl <<< "$ablation"
for p in "${list[@]}" "${abl[@]}"; do prepare_preset "$data" "$bin" "$p"; run "$p" full full on; done
for p in "${abl[@]}"; do
  run "$p" points points on
  run "$p" no_ffm no_ffm on
  run "$p" no_pca no_pca on
  run "$p" no_loop full off
done

cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
backend=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['inputs']['backend'])" \
  "$out/${list[0]}-full/report.json")
echo "Paper tables on $cpu, $(nproc) threads, render backend $backend; rate $rate," \
  "refinement iterations $refine, config ${config:-defaults}"
python3 - "$out" "$data" "$presets" "$ablation" "$lpips" <<'PY' 3< <(
  for p in "${list[@]}" "${abl[@]}"; do
    odo=$out/$p-full/trajectory_odometry.tum  # written only when a loop was applied
    [ -s "$odo" ] || odo=$out/$p-full/trajectory.tum
    echo "$p odometry $(ate "$data/$p/groundtruth.tum" "$odo")"
    echo "$p full $(ate "$data/$p/groundtruth.tum" "$out/$p-full/trajectory.tum")"
  done)
import json, math, os, sys
out, data, presets, ablation, lpips = sys.argv[1:6]
presets, ablation = presets.split(","), ablation.split(",")
ates = {}
with os.fdopen(3) as f:
    for line in f:
        p, kind, v = line.split()
        ates[(p, kind)] = float(v)

def report(p, v):
    return json.load(open(os.path.join(out, "%s-%s" % (p, v), "report.json")))

def rtf(r):
    t = r["timing"]
    return (t["live_wall_s"] + t["refine_wall_s"]) / t["stream_s"]

def lp(r):
    v = r["heldout"].get("lpips_mean")
    return "-" if v is None else "%.3f" % v

def path_m(p):
    last, total = None, 0.0
    for line in open(os.path.join(data, p, "groundtruth.tum")):
        f = line.split()
        if len(f) != 8 or line.startswith("#"):
            continue
        xyz = tuple(float(v) for v in f[1:4])
        if last:
            total += math.dist(last, xyz)
        last = xyz
    return total

print()
print("Table I: rendering on held-out views and runtime (full system)")
print()
print("| sequence | stream s | PSNR dB | SSIM | LPIPS | real-time factor | Gaussians |")
print("|---|---|---|---|---|---|---|")
for p in presets:
    r = report(p, "full")
    print("| %s | %.0f | %.2f | %.3f | %s | %.2f | %d |" %
          (p, r["timing"]["stream_s"], r["psnr_mean"], r["ssim_mean"], lp(r), rtf(r),
           r["optimizer"]["gaussians"]))
print()
print("Table II: ATE RMSE (m) after SE(3) alignment to the ground truth")
print()
print("| sequence | path m | odometry only | full (loop closure) | loops applied | consistent |")
print("|---|---|---|---|---|---|")
for p in presets:
    l = report(p, "full").get("loop_closure", {})
    print("| %s | %.0f | %.4f | %.4f | %d | %d |" %
          (p, path_m(p), ates[(p, "odometry")], ates[(p, "full")], l.get("accepted", 0),
           l.get("consistent_with_odometry", 0)))
print()
print("Table III: ablation (held-out PSNR dB / SSIM / LPIPS)")
print()
variants = [("w/o voxel-PCA & FFM", "points"), ("w/o FFM", "no_ffm"),
            ("w/o voxel-PCA", "no_pca"), ("w/o loop closure", "no_loop"), ("full", "full")]
print("| variant | " + " | ".join(ablation) + " |")
print("|---|" + "---|" * len(ablation))
ffm_note = None
for name, v in variants:
    cells = []
    for p in ablation:
        r = report(p, v)
        cells.append("%.2f / %.3f / %s" % (r["psnr_mean"], r["ssim_mean"], lp(r)))
        if v == "full":
            ffm_note = r["inputs"]["ffm"]
    print("| %s | %s |" % (name, " | ".join(cells)))
print()
print("FFM: %s" % ffm_note)
PY
