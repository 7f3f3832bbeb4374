#!/bin/sh
# Usage: mpi_sweep_test.sh QUADSMC MPIEXEC CONFIG WORKDIR
# The same sweep in one process with one thread and under mpirun -np 1, -np 2,
# and -np 2 with 2 threads per rank, must write byte-identical samples.csv and
# summary.json. 150 samples make 3 chunks of the queue (64 samples each), so the
# ranks share the work; the config mixes batch-lane and scalar samples.
set -eu
quadsmc=$1 mpiexec=$2 config=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
# CI runs as root; OpenMPI refuses root without the flag, and -np 2 may exceed the slots.
flags="--allow-run-as-root --oversubscribe"
# Under the sanitizer build, LeakSanitizer reports OpenMPI's own start-up
# allocations (held until exit by design); leaks of our code are caught by sweep_test.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
n=150
"$quadsmc" sweep --config "$config" --samples $n --out "$work/t1" --threads 1 --no-plots --no-progress >/dev/null
for run in "1 1" "2 1" "2 2"; do
  set -- $run
  np=$1 threads=$2
  "$mpiexec" $flags -np $np "$quadsmc" sweep --config "$config" --samples $n --threads $threads \
    --out "$work/np${np}t$threads" --no-plots --no-progress >/dev/null
  for f in samples.csv summary.json; do
    cmp "$work/t1/$f" "$work/np${np}t$threads/$f" ||
      { echo "mpirun -np $np --threads $threads: $f differs from one process"; exit 1; }
  done
done
# A bad config under mpirun: non-zero exit, one clear error, no output folder.
printf 'schema: quadsmc.sweep/1\nscenarios: [helix]\nsampels: 3\n' >"$work/bad.yaml"
if "$mpiexec" $flags -np 2 "$quadsmc" sweep --config "$work/bad.yaml" --out "$work/bad_out" 2>"$work/bad.err"; then
  echo "a bad config did not fail under mpirun"; exit 1
fi
grep -q "bad.yaml:3: field 'sampels'" "$work/bad.err" || { echo "unexpected error:"; cat "$work/bad.err"; exit 1; }
[ ! -e "$work/bad_out" ] || { echo "a failed run left an output folder"; exit 1; }
echo "mpirun -np 1, -np 2 and -np 2 x 2 threads match one process"
