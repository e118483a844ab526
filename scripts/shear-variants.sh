#!/usr/bin/env bash
# Shear one consolidated specimen per packing seed under several shear settings and set the
# differences they make beside the differences between packings: the evidence a shear-only
# speed-up (`shear.dt_s`, `shear.density_scaling`) needs before a scenario takes it.
#
#   scripts/shear-variants.sh OUT.md "1 2 3 4" scenarios/quick/gravel/mono-400kPa-Dr87.toml \
#       "shear.density_scaling=4,shear.dt_s=1.8e-6" ["more,settings" ...]
#
# Each seed is prepared once (`sheardem prepare`); its consolidated checkpoint is then
# sheared as the scenario says (the base) and under each variant (comma-separated --set
# overrides), each run with `run --resume` on a copy. JOBS runs at a time (default 2, one
# thread each). OUT.md gets a table per variant: for each seed the rms over the strain path of
# tau (variant minus base), the peak tau of both, sigma'_v at the end of both, the inertial
# number, the mean unbalanced-force ratio, the top/bottom difference, the shear steps, wall
# seconds and (cyclic) the cycles to liquefaction; then the rms between packings at the
# base, every pair of seeds.
set -u
[ $# -ge 4 ] || { sed -n '2,16p' "$0"; exit 2; }
OUT=$1
SEEDS=$2
SC=$3
shift 3
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${BIN:-$ROOT/target/release/sheardem}"
[ -x "$BIN" ] || (cd "$ROOT" && cargo build --release --quiet) || exit 1
# WORK keeps the runs, and a rerun reuses the finished ones; without it they go at the end
if [ -z "${WORK:-}" ]; then
  WORK="$(mktemp -d)"
  trap 'rm -rf "$WORK"' EXIT
fi
mkdir -p "$WORK"
export BIN WORK SC
prep() { # seed
  [ -f "$WORK/prep-$1/checkpoints/consolidated.ckpt" ] && return 0
  "$BIN" prepare "$SC" --seed "$1" --out "$WORK/prep-$1" --threads 1 --quiet --force \
    >"$WORK/prep-$1.log" 2>&1 || { echo "prepare seed $1 failed: $(tail -3 "$WORK/prep-$1.log")" >&2; return 1; }
}
shear() { # seed label settings
  local seed=$1 label=$2 sets=() s dir="$WORK/run-$1-$2"
  [ -f "$dir/summary.json" ] && return 0
  IFS=, read -ra list <<<"$3"
  for s in ${list[@]+"${list[@]}"}; do sets+=(--set "$s"); done
  rm -rf "$dir" && mkdir -p "$dir/checkpoints"
  cp "$WORK/prep-$seed/checkpoints/consolidated.ckpt" "$dir/checkpoints/"
  local t0=$(date +%s.%N)
  "$BIN" run "$SC" --seed "$seed" --out "$dir" --resume --threads 1 --quiet ${sets[@]+"${sets[@]}"} \
    >"$dir.log" 2>&1 || { echo "seed $seed $label failed: $(tail -3 "$dir.log")" >&2; return 1; }
  echo "$(date +%s.%N) - $t0" | bc >"$dir/wall_s"
}
export -f prep shear
for seed in $SEEDS; do printf "%s\0" "$seed"; done | xargs -0 -n 1 -P "${JOBS:-2}" bash -c 'prep "$0"' || exit 1
{
  for seed in $SEEDS; do
    printf "%s\0%s\0%s\0" "$seed" base ""
    k=0
    for v in "$@"; do k=$((k + 1)); printf "%s\0%s\0%s\0" "$seed" "v$k" "$v"; done
  done
} | xargs -0 -n 3 -P "${JOBS:-2}" bash -c 'shear "$0" "$1" "$2"' || exit 1
python3 - "$OUT" "$WORK" "$SC" "$SEEDS" "$@" <<'PY'
import csv, itertools, json, math, sys
out, work, sc, seeds, variants = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split(), sys.argv[5:]

def load(seed, label):
    d = f"{work}/run-{seed}-{label}"
    rows = list(csv.DictReader(open(f"{d}/shear.csv")))
    # the strain path (the sum of |d gamma|): gamma itself in monotonic shear, and a
    # monotone abscissa in cyclic shear too
    g, last, path = [], None, 0.0
    for r in rows:
        x = float(r["gamma_pct"])
        path += 0.0 if last is None else abs(x - last)
        last = x
        g.append(path)
    return {
        "g": g, "tau": [float(r["tau_kpa"]) for r in rows],
        "sv": float(rows[-1]["sigma_v_kpa"]), "s": json.load(open(f"{d}/summary.json")),
        "wall": float(open(f"{d}/wall_s").read()),
        "prep_steps": json.load(open(f"{work}/prep-{seed}/prepare.json"))["steps"],
    }

def at(run, x):
    g, t = run["g"], run["tau"]
    for i in range(1, len(g)):
        if g[i] >= x:
            f = (x - g[i - 1]) / (g[i] - g[i - 1]) if g[i] > g[i - 1] else 0.0
            return t[i - 1] + f * (t[i] - t[i - 1])
    return t[-1]

def rms(a, b):
    top = min(a["g"][-1], b["g"][-1])
    xs = [x for x in a["g"] if 0.0 < x <= top]
    return math.sqrt(sum((at(a, x) - at(b, x)) ** 2 for x in xs) / len(xs))

base = {s: load(s, "base") for s in seeds}
lines = [f"# Shear variants of `{sc}`", "", f"Seeds {' '.join(seeds)}; each sheared from one consolidated specimen.", ""]
def cols(r):
    s = r["s"]
    return (f'{max(r["tau"]):.2f} | {r["sv"]:.2f} | {s["inertial_number"]:.2e} | '
            f'{s["unbalanced_ratio_mean"]:.2e} | {s["top_bottom_difference"]:.3f} | '
            f'{s["steps"] - r["prep_steps"]} | {r["wall"]:.0f} | {s.get("cycles_to_liquefaction") or ""}')
for k, v in enumerate(variants, 1):
    lines += [f"## `{v}` against the scenario's shear", "",
              "| seed | tau rms, variant - base (kPa) | peak tau (kPa) | sigma'_v at the end (kPa) | I | unbalanced | top/bottom | shear steps | wall (s) | cycles to liquefaction |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    diffs = []
    for s in seeds:
        r = load(s, f"v{k}")
        d = rms(r, base[s])
        diffs.append(d)
        lines.append(f"| {s} base | | {cols(base[s])} |")
        lines.append(f"| {s} variant | {d:.3f} | {cols(r)} |")
    lines += ["", f"rms of the variant's difference: mean {sum(diffs) / len(diffs):.3f} kPa, largest {max(diffs):.3f} kPa", ""]
pairs = [rms(base[a], base[b]) for a, b in itertools.combinations(seeds, 2)]
if pairs:
    lines += [f"Between packings at the base, every pair: mean {sum(pairs) / len(pairs):.3f} kPa, least {min(pairs):.3f}, largest {max(pairs):.3f}", ""]
open(out, "w").write("\n".join(lines))
print("\n".join(lines))
PY
