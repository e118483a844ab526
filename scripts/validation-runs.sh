#!/usr/bin/env bash
# Run scenarios to their end and add each to validation/runs/ (`sheardem validate --collect`),
# then regenerate docs/validation.md from every committed run.
#
#   scripts/validation-runs.sh quick/steel/A-1 quick/gravel/mono-100kPa-Dr49 [more ...]
#   SEED=2 THREADS=1 scripts/validation-runs.sh steel/A-1
#
# A scenario is named by its path under scenarios/ without .toml. SEED is the packing seed
# (default: the scenario's own, 1), THREADS the run's threads (default: all cores). Runs go to
# out/validation/NAME and are resumed from their checkpoints when the script is run again.
set -eu
[ $# -ge 1 ] || { sed -n '2,10p' "$0"; exit 2; }
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BIN="${BIN:-$ROOT/target/release/sheardem}"
[ -x "$BIN" ] || cargo build --release --quiet
seed_args=()
[ -n "${SEED:-}" ] && seed_args=(--seed "$SEED")
thread_args=()
[ -n "${THREADS:-}" ] && thread_args=(--threads "$THREADS")
for sc in "$@"; do
  [ -f "scenarios/$sc.toml" ] || { echo "no scenario scenarios/$sc.toml" >&2; exit 2; }
  name="$(echo "$sc" | tr '/' '-')-s${SEED:-1}"
  out="out/validation/$name"
  if [ -f "$out/summary.json" ]; then
    :
  elif [ -d "$out" ]; then
    "$BIN" run "scenarios/$sc.toml" --out "$out" --resume ${seed_args[@]+"${seed_args[@]}"} ${thread_args[@]+"${thread_args[@]}"} --quiet
  else
    "$BIN" run "scenarios/$sc.toml" --out "$out" ${seed_args[@]+"${seed_args[@]}"} ${thread_args[@]+"${thread_args[@]}"} --quiet
  fi
  cmd="sheardem run scenarios/$sc.toml${SEED:+ --seed $SEED}${THREADS:+ --threads $THREADS}"
  "$BIN" validate --collect "$out" --name "$name" --scenario "$sc" --command "$cmd"
done
