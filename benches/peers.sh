#!/usr/bin/env bash
# Side-by-side timing of the ringpack benchmark: sheardem against LIGGGHTS and LAMMPS on the
# same packing, the same contact law and the same 2,000 steps, in one run on this machine,
# so that the printed ratios compare like with like.
#
#   benches/peers.sh                 # 3 rounds, 1 and 2 processes/threads, medians + ratios
#   REPS=5 benches/peers.sh          # more rounds
#   CASES="sheardem:2 liggghts:2" benches/peers.sh
#
# Installs liggghts, lammps and openmpi-bin with apt-get when they are missing (needs root or
# sudo and the Debian archive). The packing is benches/data/ringpack.xyzr, the peers' input
# scripts are in benches/peers/ (ringpack.liggghts.in, ringpack.lammps.in, and xyzr2data.py,
# which converts the packing to their data file). Every round
# runs each case once, in turn, so a slow spell of the machine hits every code alike.
# Writes target/peers/runs.tsv (one line per run) and prints the median table.
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PACKING="${PACKING:-$ROOT/benches/data/ringpack.xyzr}"
PEERS="$ROOT/benches/peers"
REPS="${REPS:-3}"
CASES="${CASES:-sheardem:1 liggghts:1 lammps:1 sheardem:2 liggghts:2 lammps:2}"
STEPS=2000
OUT="$ROOT/target/peers"
mkdir -p "$OUT"
[ -f "$PACKING" ] || { echo "no $PACKING (set PACKING=...)"; exit 1; }

need=()
case "$CASES" in *liggghts*) command -v liggghts >/dev/null || need+=(liggghts) ;; esac
case "$CASES" in *lammps*) command -v lmp >/dev/null || need+=(lammps) ;; esac
command -v mpirun >/dev/null || need+=(openmpi-bin)
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  echo "installing ${need[*]} with apt-get" >&2
  $SUDO apt-get install -y "${need[@]}" >"$OUT/apt.log" 2>&1 ||
    { $SUDO apt-get update >>"$OUT/apt.log" 2>&1 && $SUDO apt-get install -y "${need[@]}" >>"$OUT/apt.log" 2>&1; } ||
    { echo "apt-get could not install ${need[*]}: see $OUT/apt.log" >&2; exit 1; }
fi

(cd "$ROOT" && cargo build --release --quiet) || exit 1
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/sheardem"
# the peers read ringpack.data, converted from the same packing
WORK="$OUT/work"
mkdir -p "$WORK"
cp "$PEERS"/ringpack.liggghts.in "$PEERS"/ringpack.lammps.in "$WORK"/
python3 "$PEERS/xyzr2data.py" "$PACKING" "$WORK/ringpack.data" >/dev/null || exit 1
export OMP_NUM_THREADS=1
MPI=(mpirun -np 2)
[ "$(id -u)" = 0 ] && MPI=(mpirun --allow-run-as-root -np 2)

TSV="$OUT/runs.tsv"
printf "code\tprocs\trep\tloop_s\tcontacts\n" >"$TSV"
run_case() { # code procs rep
  local code=$1 np=$2 log="$OUT/$1-$2-$3.log" loop="nan" contacts="nan"
  case "$code" in
    sheardem)
      "$BIN" bench ringpack --input "$PACKING" --steps $STEPS --threads "$np" --json >"$log" 2>&1
      loop=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_s'])" "$log" 2>/dev/null || echo nan)
      contacts=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['contacts'])" "$log" 2>/dev/null || echo nan) ;;
    liggghts | lammps)
      local exe=liggghts in=ringpack.liggghts.in
      [ "$code" = lammps ] && exe=lmp in=ringpack.lammps.in
      if [ "$np" = 1 ]; then (cd "$WORK" && "$exe" -in "$in" -log none) >"$log" 2>&1
      else (cd "$WORK" && "${MPI[@]}" "$exe" -in "$in" -log none) >"$log" 2>&1; fi
      loop=$(sed -n "s/^Loop time of \([0-9.eE+-]*\) on .* for $STEPS steps.*/\1/p" "$log" | tail -1)
      [ -n "$loop" ] || loop=nan
      contacts=$(sed -n 's/.*RINGPACK_CONTACTS \([0-9.eE+-]*\).*/\1/p' "$log" | tail -1)
      [ -n "$contacts" ] || contacts=nan ;;
  esac
  printf "%s\t%s\t%s\t%s\t%s\n" "$code" "$np" "$3" "$loop" "$contacts" | tee -a "$TSV" >&2
}
for rep in $(seq 1 "$REPS"); do
  for c in $CASES; do run_case "${c%%:*}" "${c##*:}" "$rep"; done
done

python3 - "$TSV" $STEPS <<'PY'
import statistics as st, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
steps = int(sys.argv[2])
med = {}
for code, np_, _, loop, c in rows:
    if loop != "nan":
        med.setdefault((code, np_), []).append(float(loop))
contacts = {(r[0], r[1]): r[4] for r in rows}
print("| code | procs/threads | median loop s | runs, s | contacts | us/particle-step | LIGGGHTS time / this |")
print("|---|---|---|---|---|---|---|")
for (code, np_), ts in sorted(med.items(), key=lambda kv: (kv[0][1], kv[0][0])):
    m = st.median(ts)
    lig = med.get(("liggghts", np_))
    ratio = "%.2f" % (st.median(lig) / m) if lig else "n/a"
    print("| %s | %s | %.3f | %s | %s | %.3f | %s |" % (code, np_, m, " ".join("%.2f" % t for t in ts),
          contacts[(code, np_)], m / steps / 10636 * 1e6, ratio))
for code in sorted({k[0] for k in med}):
    if (code, "1") in med and (code, "2") in med:
        print("%s 1 -> 2: %.2fx" % (code, st.median(med[(code, "1")]) / st.median(med[(code, "2")])))
PY
