#!/bin/sh
# Usage: walkthrough_test.sh QUADSMC EXAMPLES_DIR TUNE_CONFIG WORKDIR
# README.md "Your own vehicle", end to end through the real program at reduced
# size: the user's vehicle (examples/own_vehicle/my_quad.yaml, 30 ms motor lag)
# flies an excitation and a survey flight; calibrate identifies the vehicle and
# the anchors; tune tunes on both; export verifies and writes the firmware,
# whose header names the SHA-256 of the gains, calibration and vehicle files.
set -eu
q=$1 ex=$2 config=$3 w=$4
rm -rf "$w" && mkdir -p "$w"
fail() { echo "walkthrough: $*"; exit 1; }
sha() { sha256sum "$1" | cut -d' ' -f1; }
# Reads `key: number` (first match) from a YAML file.
num() { sed -n "s/^ *$2: *\([-0-9.eE+]*\).*/\1/p" "$1" | head -n 1; }
# |a - b| <= tol * |b|
within() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; exit !(d <= t * m) }'; }

# 1. The flights (a real user flies them; the simulator knows its inputs).
"$q" simulate --scenario excitation --vehicle "$ex/my_quad.yaml" --anchors "$ex/my_site_survey.yaml" --duration-s 30 \
  --out "$w/excitation" --no-plots >"$w/excitation.txt" || fail "simulate excitation"
grep -q completed "$w/excitation.txt" || fail "the excitation flight diverged: $(cat "$w/excitation.txt")"
for f in imu.csv truth.csv motors.csv uwb.csv anchors.yaml log.yaml; do
  [ -s "$w/excitation/flight_log/$f" ] || fail "excitation flight_log/$f missing"
done
"$q" simulate --scenario "$ex/my_site_survey.yaml" --flight-log --out "$w/survey" --no-plots >/dev/null ||
  fail "simulate survey"

# 2. Identify the vehicle (auto: motors + IMU + truth) and the anchors (survey).
"$q" calibrate --log "$w/excitation/flight_log" --out "$w/my_quad_identified.yaml" >"$w/identify.txt" ||
  fail "calibrate vehicle"
"$q" calibrate --log "$w/survey/flight_log" --method survey --out "$w/calibration.yaml" >/dev/null ||
  fail "calibrate survey"
# The walk-through's own targets on a 30 s flight (the 60 s ones are in
# vehicle_identification_test): mass 1 %, rotor drag x 20 % of the truth.
v=$w/my_quad_identified.yaml
within "$(num "$v" mass_kg)" 1.3 0.01 || fail "identified mass $(num "$v" mass_kg), truth 1.3"
# The motor lag is in the vehicle the tuner flies (30 ms +- 20 %; the test of
# the identification itself is tighter).
within "$(num "$v" time_constant_s)" 0.03 0.2 || fail "identified motor lag $(num "$v" time_constant_s), truth 0.03"
# The rotor drag across the rotors (truth 0.39 N s/m in x) to the 20 % target of docs/calibration.md.
dx=$(sed -n 's/^rotor_drag_Ns_per_m: *\[\([-0-9.eE+]*\),.*/\1/p' "$v")
within "$dx" 0.39 0.2 || fail "identified rotor drag x '$dx', truth 0.39"
grep -q "id: 6" "$w/excitation/flight_log/anchors.yaml" || fail "the excitation did not range to the site's anchors"
grep -q "id: 6" "$w/calibration.yaml" || fail "the survey did not calibrate the six anchors"

# 3. Tune on them, 4. export with the same files.
st=0
"$q" tune --config "$config" --calibration "$w/calibration.yaml" --vehicle "$v" --out "$w/tune" --threads 2 \
  --no-progress >/dev/null 2>&1 || st=$?
[ "$st" -eq 0 ] || [ "$st" -eq 3 ] || fail "tune exited $st"
g=$w/tune/gains.yaml
grep -q "$(sha "$w/calibration.yaml")" "$g" || fail "gains.yaml does not name the calibration's hash"
grep -q "$(sha "$v")" "$g" || fail "gains.yaml does not name the vehicle's hash"
"$q" export --gains "$g" --calibration "$w/calibration.yaml" --vehicle "$v" --out "$w/fw" >"$w/export.txt" 2>&1 ||
  fail "export: $(cat "$w/export.txt")"
h=$w/fw/quadsmc_config.h
for f in "$g" "$w/calibration.yaml" "$v"; do
  grep -q "$(sha "$f")" "$h" || fail "the header does not name the sha256 of $(basename "$f")"
done
! grep -q WARNING "$h" || fail "export warned: $(grep WARNING "$h")"
! grep -q "$w" "$h" || fail "the header names the user's directory $w"
echo "walkthrough: excitation + survey -> calibrate -> tune -> export, provenance chain complete"
