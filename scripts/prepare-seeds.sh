#!/usr/bin/env bash
# Prepare scenarios on many packing seeds (`sheardem prepare`, preparation and consolidation
# only) and tabulate what each reached: the check that a scenario runs on any seed, and the
# spread of its void ratio over seeds.
#
#   scripts/prepare-seeds.sh OUT.tsv "1 2 3" scenarios/quick/steel/A-1.toml [more.toml ...]
#   JOBS=2 SET="consolidation.max_tries=1" scripts/prepare-seeds.sh ...
#
# JOBS runs at a time (default 2, each on one thread); SET is a space-separated list of
# --set overrides. One line per run in OUT.tsv: scenario, seed, ok or the error, void ratio,
# target, tries, preparation friction, peak speed and paused steps of the radius expansion,
# wall seconds. A summary per scenario (runs, refusals, mean and spread of e) follows.
set -u
[ $# -ge 3 ] || { sed -n '2,12p' "$0"; exit 2; }
OUT=$1
SEEDS=$2
shift 2
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${BIN:-$ROOT/target/release/sheardem}"
[ -x "$BIN" ] || (cd "$ROOT" && cargo build --release --quiet) || exit 1
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
export BIN WORK SET
one() { # scenario seed
  local sc=$1 seed=$2 sets=() s
  for s in ${SET:-}; do sets+=(--set "$s"); done
  local dir="$WORK/$(basename "$sc" .toml)-$seed"
  if "$BIN" prepare "$sc" --seed "$seed" --out "$dir" --threads 1 --json --force ${sets[@]+"${sets[@]}"} \
    >"$dir.json" 2>"$dir.err"; then
    python3 - "$sc" "$seed" "$dir.json" <<'PY'
import json, sys
sc, seed, path = sys.argv[1:]
v = json.load(open(path))
x = v["expansion"]
t = v["void_ratio_target"]
print("\t".join([sc, seed, "ok", f'{v["void_ratio_consolidated"]:.4f}',
                 "" if t is None else f"{t:.4f}", str(v["preparation_tries"]),
                 f'{v["preparation_friction"]:.3f}', f'{x["peak_speed_m_s"]:.2f}',
                 str(x["paused_steps"]), f'{v["wall_s"]:.1f}']))
PY
  else
    printf "%s\t%s\t%s\t\t\t\t\t\t\t\n" "$sc" "$seed" "$(tr '\t\n' '  ' <"$dir.err" | cut -c1-300)"
  fi
  rm -rf "$dir"
}
export -f one
printf "scenario\tseed\tstatus\tvoid_ratio\ttarget\ttries\tfriction\tpeak_speed_m_s\tpaused_steps\twall_s\n" >"$OUT"
for sc in "$@"; do for seed in $SEEDS; do printf "%s\0%s\0" "$sc" "$seed"; done; done |
  xargs -0 -n 2 -P "${JOBS:-2}" bash -c 'one "$0" "$1"' >>"$OUT"
python3 - "$OUT" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
for sc in dict.fromkeys(r["scenario"] for r in rows):
    rs = [r for r in rows if r["scenario"] == sc]
    ok = [float(r["void_ratio"]) for r in rs if r["status"] == "ok"]
    line = f"{sc}: {len(rs)} seeds, {len(rs) - len(ok)} failed"
    if ok:
        sd = statistics.stdev(ok) if len(ok) > 1 else 0.0
        line += f"; e mean {statistics.mean(ok):.4f}, sd {sd:.4f}, min {min(ok):.4f}, max {max(ok):.4f}"
        line += f"; peak speed max {max(float(r['peak_speed_m_s']) for r in rs if r['status'] == 'ok'):.2f} m/s"
    print(line)
PY
