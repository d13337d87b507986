#!/usr/bin/env bash
# Produces BENCHMARKS.md's accuracy tables with `ashlar evaluate` (its JSON, formatted by
# python3): propagation on demo seeds 7, 3 and 11, damage from the demo's labelled cloud
# and masks, and merlon masks segmented from the demo's detector boxes.
# Usage: scripts/accuracy_tables.sh [ASHLAR] [WORKDIR]
#   ASHLAR   the binary (default target/release/ashlar; build it with cargo build --release)
#   WORKDIR  where the scenes and results go (default /tmp/ashlar-accuracy)
set -euo pipefail
ashlar=$(realpath "${1:-target/release/ashlar}")
work=${2:-/tmp/ashlar-accuracy}
mkdir -p "$work"
cd "$work"

demo() { # seed points images size -> scene folder name
    local dir="demo-$1-$2"
    [ -f "$dir/scene.json" ] || "$ashlar" demo --headless --out "$dir" --seed "$1" --points "$2" --images "$3" --size "$4" >/dev/null
    echo "$dir"
}

# The anomaly mIoU and its classes from an evaluate JSON.
propagation_row() { # label photos json
    python3 - "$1" "$2" "$3" <<'PY'
import json, sys
label, photos, path = sys.argv[1:]
e = json.load(open(path))
iou = {c["name"]: c["iou"] for c in e["classes"]}
names = ["lichen", "encrusted element", "unwanted vegetation", "healing material"]
values = [iou.get(n, 0.0) for n in names]
print(f"| {label} | {photos} | {sum(values) / len(values):.3f} | " + " ".join(f"{v:.3f}" for v in values) + " |")
PY
}

echo "| scene | photos | anomaly mIoU | per class (lichen, encrusted, vegetation, healing) |"
echo "|---|---|---|---|"
for seed in 7 3 11; do
    scene=$(demo "$seed" 300000 12 1000x750)
    if [ "$seed" = 7 ]; then
        triple="triple-$seed"
        rm -rf "$triple" && mkdir -p "$triple"
        for image in IMG_0004 IMG_0007 IMG_0009; do cp "$scene/gt/masks/$image.png" "$triple/"; done
        "$ashlar" propagate "$scene" --masks "$triple" --out "$triple.ply" >/dev/null
        "$ashlar" evaluate "$triple.ply" --truth "$scene/gt/cloud_labels.ply" --json "$triple.json" >/dev/null
        propagation_row "seed $seed" "IMG_0004/0007/0009" "$triple.json"
    fi
    "$ashlar" propagate "$scene" --masks "$scene/gt/masks" --out "all-$seed.ply" >/dev/null
    "$ashlar" evaluate "all-$seed.ply" --truth "$scene/gt/cloud_labels.ply" --json "all-$seed.json" >/dev/null
    propagation_row "seed $seed" "all 12" "all-$seed.json"
done

damage_row() { # label from json
    python3 - "$1" "$2" "$3" <<'PY'
import json, sys
label, source, path = sys.argv[1:]
e = json.load(open(path))
o, m = e["objects"], e["missing"]
v, p = e["volume_reduction_error"], e["localization_error"]
ml = m["localization_error"]
print(f"| {label} | {source} | {o['matched']}/{o['true_objects']} | {e['grade']['accuracy']:.3f} "
      f"| {v['mean']:.2f} / {v['max']:.2f} | {p['max']:.3f} | {m['found']}/{m['true_missing']} "
      f"| {ml['max'] if ml else float('nan'):.3f} |")
PY
}

echo
echo "| scene | objects from | matched | grade accuracy | reduction error mean / max (points) | worst localization (m) | missing found | worst missing localization (m) |"
echo "|---|---|---|---|---|---|---|---|"
for seed in 1 3 7 11; do
    scene=$(demo "$seed" 600000 12 1600x1200)
    "$ashlar" damage "$scene" --instances "$scene/gt/cloud_labels.ply" --out "damage-cloud-$seed.csv" >/dev/null
    "$ashlar" evaluate "damage-cloud-$seed.csv" --truth "$scene/gt/objects.csv" --json "damage-cloud-$seed.json" >/dev/null
    damage_row "seed $seed" "labelled cloud" "damage-cloud-$seed.json"
    if [ "$seed" = 1 ]; then
        "$ashlar" damage "$scene" --masks "$scene/gt/masks" --out "damage-masks-$seed.csv" >/dev/null
        "$ashlar" evaluate "damage-masks-$seed.csv" --truth "$scene/gt/objects.csv" --json "damage-masks-$seed.json" >/dev/null
        damage_row "seed $seed" "masks on 12 photos (mesh)" "damage-masks-$seed.json"
    fi
done

echo
echo "| scene | segmenter | merlon IoU | merlon precision / recall | instance precision / recall | instance AP at 0.5 |"
echo "|---|---|---|---|---|---|"
scene=$(demo 1 600000 12 1600x1200)
rm -rf boxes-classic
"$ashlar" segment "$scene/images" --boxes "$scene/gt/boxes.json" --classic --out-masks boxes-classic >/dev/null
"$ashlar" evaluate boxes-classic --truth "$scene/gt/masks" --json boxes-classic.json >/dev/null
python3 - boxes-classic.json <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))
m = next(c for c in e["classes"] if c["name"] == "merlon")
i = e["instances"]
print(f"| seed 1, 12 photos of 1600 × 1200 | weight-free, one box per merlon | {m['iou']:.3f} "
      f"| {m['precision']:.3f} / {m['recall']:.3f} | {i['precision']:.3f} / {i['recall']:.3f} | {i['ap']:.3f} |")
PY
