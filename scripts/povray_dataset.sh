#!/bin/sh
# A simulated session whose images POV-Ray draws, observed and compared with the truth
# (docs/rendering.md, "POV-Ray"):
#   scripts/povray_dataset.sh SESSION.yaml OUT [PMCAL]
# OUT/sim: `pmcal simulate` (pose sets, truth/); OUT/render: `pmcal render --engine povray`
# of the same configurations with the true geometry; OUT/dataset: the simulated dataset
# with POV-Ray's images, then `pmcal observe`; prints compare_observations.py's figures.
set -eu
session=$1
out=$2
pmcal=${3:-pmcal}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
"$pmcal" simulate "$session" -o "$out/sim"
# The session's scene with the true geometry and the simulated configurations.
{
  grep -v -E '^(truth|pose_sets|measurement|seed|noise|methods|trials|  )' "$session" || true
  echo "geometry: sim/truth/geometry.yaml"
  echo "joints: sim/joints.csv"
} > "$out/povray_scene.yaml"
"$pmcal" render "$out/povray_scene.yaml" -o "$out/render" --engine povray
rm -rf "$out/dataset"
cp -r "$out/sim" "$out/dataset"
rm -f "$out/dataset/board_poses.csv" "$out/dataset/leg_lines.csv"
# Image k of the render is row k of joints.csv.
tail -n +2 "$out/sim/joints.csv" | grep -v '^#' | cut -d, -f1 | {
  k=0
  while read -r name; do
    cp "$out/render/$k.png" "$out/dataset/images/$name"
    k=$((k + 1))
  done
}
# The truth under the dataset's image names.
awk -F, 'NR == FNR { if (FNR > 1 && $0 !~ /^#/) name[n++] = $1; next }
         /^#/ || /^image,/ { print; next }
         { sub(/\.png$/, "", $1); $1 = name[$1]; print }' OFS=, \
  "$out/sim/joints.csv" "$out/render/truth.csv" > "$out/truth.csv"
"$pmcal" observe "$out/dataset" --overlay "$out/overlay"
/usr/bin/python3 "$here/compare_observations.py" "$out/dataset" "$out/truth.csv"
