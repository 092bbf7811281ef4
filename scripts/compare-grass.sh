#!/usr/bin/env bash
# Our exact planner against GRASS GIS (r.cost + r.drain) on the same cost raster:
# `svin-train route` plans a route and writes cost.tif (the per-cell cost it planned
# on); GRASS plans from the same start to the same goal on that cost.tif. Prints both
# routes' costs under both edge-cost conventions (ours: l_a * c(from), l_a = 1 or
# sqrt(2); GRASS: the mean of the two cells' costs times the step length) and both
# planners' times. Not part of the default test run (installs grass-core when missing).
#
# Usage: scripts/compare-grass.sh [DTM START_LON,LAT GOAL_LON,LAT [IMAGE]]
# Without arguments: a generated 4096 x 4096 world, from cell (200, 200) to (3900, 3900).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v grass >/dev/null || { apt-get update -qq; DEBIAN_FRONTEND=noninteractive apt-get install -y -qq grass-core; }
command -v gdal_translate >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gdal-bin
cargo build -q --release -p svin-train
B=${CARGO_TARGET_DIR:-target}/release/svin-train
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
if [ $# -ge 3 ]; then
    name=$(basename "$1"); img=(); [ $# -ge 4 ] && img=(--image "$4")
    "$B" route --dem "$1" "${img[@]}" --start "$2" --goal "$3" --out "$d/r" --json --quiet > "$d/route.json"
else
    name="world 4096x4096"
    "$B" gen terrain-world --size 4096 --seed 1 --out "$d/w.tif" --quiet 2>/dev/null
    "$B" route --dem "$d/w.tif" --image "$d/w.image.tif" --coords cell --start 200,200 --goal 3900,3900 \
        --out "$d/r" --json --quiet > "$d/route.json"
fi
# The route's ends in map coordinates (first and last CSV rows).
read -r sx sy < <(awk -F, 'NR==2 {print $3, $4}' "$d/r/route.csv")
read -r gx gy < <(tail -1 "$d/r/route.csv" | awk -F, '{print $3, $4}')
gdal_translate -q -of ENVI "$d/r/cost.tif" "$d/cost.bin"
grass -c "$d/r/cost.tif" -e "$d/loc"
cat > "$d/grass.sh" <<G
set -e
r.in.gdal --q input=$d/r/cost.tif output=cost
g.region raster=cost
s=\$(date +%s.%N)
r.cost --q input=cost output=cum outdir=dir start_coordinates=$sx,$sy stop_coordinates=$gx,$gy --o
m=\$(date +%s.%N)
r.drain --q -d input=cum direction=dir start_coordinates=$gx,$gy output=drain drain=drainv --o
e=\$(date +%s.%N)
echo "\$s \$m \$e" > $d/grass_times
v.out.ascii --q input=drainv type=line format=wkt > $d/grass_path.wkt
G
grass "$d/loc/PERMANENT" --exec bash "$d/grass.sh" >/dev/null 2>"$d/grass.err" || { cat "$d/grass.err"; exit 1; }
python3 - "$d" "$name" <<'PY'
import json, math, re, sys
from array import array
d, name = sys.argv[1], sys.argv[2]
j = json.load(open(f"{d}/route.json"))
hdr = open(f"{d}/cost.hdr").read()
W = int(re.search(r"samples\s*=\s*(\d+)", hdr).group(1)); H = int(re.search(r"lines\s*=\s*(\d+)", hdr).group(1))
c = array("f"); c.frombytes(open(f"{d}/cost.bin", "rb").read())
info = open(f"{d}/r/route.csv").read().splitlines()[1:]
gt = None
# The geotransform from GDAL's ENVI header ("map info" = {proj, 1, 1, x0, y0, dx, dy, ...}).
mi = re.search(r"map info\s*=\s*\{([^}]*)\}", hdr).group(1).split(",")
x0, y0, dx, dy = float(mi[3]), float(mi[4]), float(mi[5]), float(mi[6])
cell = lambda x, y: (int((y0 - y) // dy), int((x - x0) // dx))
ours = [cell(float(r.split(",")[2]), float(r.split(",")[3])) for r in info]
pts = []
for m in re.finditer(r"LINESTRING\s*\(([^)]*)\)", open(f"{d}/grass_path.wkt").read()):
    pts += [tuple(map(float, p.split()[:2])) for p in m.group(1).split(",")]
grass = [cell(x, y) for x, y in pts]
if grass and grass[0] != ours[-1]: grass = grass[::-1]   # r.drain runs goal -> start
grass = grass[::-1]
dedup = [p for i, p in enumerate(grass) if i == 0 or p != grass[i - 1]]
def costs(path):
    a = b = 0.0
    for (r0, c0), (r1, c1) in zip(path, path[1:]):
        l = math.sqrt(2) if r0 != r1 and c0 != c1 else 1.0
        ca, cb = c[r0 * W + c0], c[r1 * W + c1]
        a += l * ca; b += l * dx * (ca + cb) / 2
    return a, b
oa, ob = costs(ours); ga, gb = costs(dedup)
s, m, e = map(float, open(f"{d}/grass_times").read().split())
ours_s = j["phases"]["planner_s"]
print(f"{name}: ours l_a*c {oa:.1f} / mean-cost {ob:.1f}; GRASS l_a*c {ga:.1f} / mean-cost {gb:.1f} "
      f"(ours {100*(oa/ga-1):+.2f}% / {100*(ob/gb-1):+.2f}%); our exact planner {ours_s:.2f} s, "
      f"r.cost {m-s:.2f} s (+ r.drain {e-m:.2f} s): {(m-s)/max(ours_s,1e-9):.1f}x")
PY
