#!/bin/sh
# Usage: mpi_tune_test.sh QUADSMC MPIEXEC CONFIG WORKDIR
# The same tune in one process with one thread and under mpirun -np 1 and -np 2
# (each evaluation's scenario runs spread over the ranks) must write the same
# gains.yaml, byte for byte apart from the wall time.
set -eu
quadsmc=$1 mpiexec=$2 config=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
# CI runs as root; OpenMPI refuses root without the flag, and -np 2 may exceed the slots.
flags="--allow-run-as-root --oversubscribe"
# OpenMPI's own start-up allocations are held until exit by design (see the sweep's MPI test).
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
# Exit 0 (pass) or 3 (the few evaluations did not beat the start): both write complete outputs.
run() { "$@" >/dev/null 2>&1 || [ $? -eq 3 ]; }
run "$quadsmc" tune --config "$config" --out "$work/t1" --threads 1 --no-progress
grep -v wall_time_s "$work/t1/gains.yaml" >"$work/t1.gains"
for np in 1 2; do
  run "$mpiexec" $flags -np $np "$quadsmc" tune --config "$config" --out "$work/np$np" --threads 1 --no-progress
  grep -v wall_time_s "$work/np$np/gains.yaml" >"$work/np$np.gains"
  cmp "$work/t1.gains" "$work/np$np.gains" || { echo "mpirun -np $np: gains.yaml differs from one process"; exit 1; }
done
# A bad config under mpirun: non-zero exit, one clear error from rank 0, no output folder.
sed 's/max_evaluations: 8/max_evaluation: 8/' "$config" >"$work/bad.yaml"
if "$mpiexec" $flags -np 2 "$quadsmc" tune --config "$work/bad.yaml" --out "$work/bad_out" 2>"$work/bad.err"; then
  echo "a bad config did not fail under mpirun"; exit 1
fi
grep -q "bad.yaml:21: field 'search.stages\[0\].max_evaluation'" "$work/bad.err" || { echo "unexpected error:"; cat "$work/bad.err"; exit 1; }
[ ! -e "$work/bad_out" ] || { echo "a failed run left an output folder"; exit 1; }
echo "tune: mpirun -np 1 and -np 2 match one process"
