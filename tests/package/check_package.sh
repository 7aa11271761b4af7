#!/bin/sh
# The CMake package from outside: `cmake --install` of the build tree into WORK/prefix, then
# examples/custom_probe configured with find_package(kickscope) against that prefix alone, built, and run on
# cases/dam_break.json for 0.5 s. Checks: the installed package files name no path of the source or build
# tree; the run's series.csv has the probe's columns, events.jsonl and run.log its event; and the run has
# the state hash of `kickscope run` over the same case (a probe only reads the simulation).
# usage: check_package.sh BUILD_DIR KICKSCOPE WORK_DIR
set -eu
build=$(cd "$1" && pwd)
kickscope=$2
work=$3
source=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAILED: $*"; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
if grep -rl -e "$source" -e "$build" "$work/prefix/lib" "$work/prefix/include" 2> /dev/null | grep -v '\.a$'; then
  fail "the installed files above name the source or build tree"
fi
cmake -S "$source/examples/custom_probe" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" || { cat "$work/configure.log"; fail "configure"; }
cmake --build "$work/build" -j 2 > "$work/build.log" || { cat "$work/build.log"; fail "build"; }

export OMP_WAIT_POLICY=passive
"$work/build/vorticity_run" "$source/cases/dam_break.json" "$work/run" 0.5 40 > "$work/run.out" 2>&1 ||
  { cat "$work/run.out"; fail "vorticity_run"; }
"$kickscope" run "$source/cases/dam_break.json" --out "$work/plain" --end-time 0.5 --threads 1 --quiet

head -n 1 "$work/run/series.csv" | tr ',' '\n' | grep -qx 'vorticity.min' || fail "series.csv has no vorticity.min"
head -n 1 "$work/run/series.csv" | tr ',' '\n' | grep -qx 'vorticity.max' || fail "series.csv has no vorticity.max"
events=$(grep -c '"probe":"vorticity"' "$work/run/events.jsonl") || fail "events.jsonl has no vorticity event"
grep -q 'vorticity [0-9.]* 1/s at particle' "$work/run/run.log" || fail "run.log has no vorticity line"
hash_of() { sed -n 's/.*"state_hash": *"\([0-9a-f]*\)".*/\1/p' "$1/summary.json"; }
[ "$(hash_of "$work/run")" = "$(hash_of "$work/plain")" ] ||
  fail "state hash $(hash_of "$work/run") with the probe, $(hash_of "$work/plain") without"
echo "installed $(grep -c Installing "$work/install.log") files; vorticity_run: $events vorticity event(s)," \
  "state hash $(hash_of "$work/run") as kickscope run's"
grep 'vorticity' "$work/run/run.log" | head -n 2
rm -rf "$work"
