#!/usr/bin/env bash
# Exports paper_smc, the paper_pd gains and paper_pid (one header schema, the controller
# kind in it) with a calibration, then compiles each output as firmware would:
# host gcc -std=c99 strict (and runs it), the Arm Cortex-M4 cross compiler
# (skipped with a message when absent), and two schema mismatches that must NOT compile.
# Usage: compile_c_test.sh QUADSMC_BINARY HOST_CC
set -euo pipefail
quadsmc=$1
cc=${2:-gcc}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/cal.yaml" <<'YAML'
anchors:
  - {id: 0, position_m: [0, 0, 2], range_bias_m: 0.07, position_sigma_m: [0.01, 0.01, 0.02]}
  - {id: 1, position_m: [0, 4, 2], position_sigma_m: [0.01, 0.01, 0.02]}
imu:
  gyro_bias_radps: [0.001, -0.002, 0.0005]
  accel_bias_mps2: [0.05, -0.03, 0.12]
  gyro_matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
YAML
# PD has no integral action and fails the default set's mass-step scenarios on its late position
# RMS, so it is exported with the paper_pd gains and the scenarios without a mass step.
cat > "$work/pd.yaml" <<'YAML'
schema: quadsmc.gains/1
controller: pd
outer: {kp: 18, kd: 10}
inner: {kR: 50, kw: 15}
validation:
  scenarios: [helix, circle, rectangle]
YAML
"$quadsmc" export --gains paper_smc --calibration "$work/cal.yaml" --out "$work/fw_smc" > /dev/null
"$quadsmc" export --gains "$work/pd.yaml" --calibration "$work/cal.yaml" --out "$work/fw_pd" > /dev/null
"$quadsmc" export --gains paper_pid --calibration "$work/cal.yaml" --out "$work/fw_pid" > /dev/null
cat > "$work/main.c" <<'C'
#include "quadsmc_config.h"
/* A firmware-like use: one outer and ten inner steps at hover. */
int main(void) {
  quadsmc_controller_state s;
  quadsmc_state x = {{0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}, {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}, {0.0f, 0.0f, 0.0f}};
  quadsmc_reference r = {{0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0.0f, 0.0f, 0.0f};
  quadsmc_inner_output out;
  int k;
  float expect;
  quadsmc_controller_init(&s);
  quadsmc_outer_step(&quadsmc_config_controller, &s, &x, &r);
  for (k = 0; k < 10; ++k) quadsmc_inner_step(&quadsmc_config_controller, &s, &x, &out);
  expect = quadsmc_config_controller.vehicle.mass_kg * quadsmc_config_controller.vehicle.gravity_mps2;
  /* at hover the thrust is m g (to float32 rounding) and each motor carries a quarter */
  if (out.thrust_N < expect * 0.9999f || out.thrust_N > expect * 1.0001f) return 1;
  if (out.motor_thrust_N[0] < 0.2499f * expect || out.motor_thrust_N[0] > 0.2501f * expect) return 2;
  /* the estimator section is there and holds the defaults (3-dof position gate, 1 kHz IMU) */
  if (quadsmc_config_estimator.ekf_gate_dof != 3 || quadsmc_config_estimator.imu_rate_hz != 1000.0f) return 3;
  /* the header names its law, and it is the one exported */
  if (quadsmc_config_controller.controller_kind != QUADSMC_CONFIG_CONTROLLER_KIND ||
      QUADSMC_CONFIG_CONTROLLER_KIND != EXPECT_KIND) return 4;
  return (int)quadsmc_config_anchors[0].id + QUADSMC_CONFIG_HAS_IMU_ACCEL_MATRIX;
}
C
flags="-std=c99 -Wall -Wextra -Werror -pedantic -Wdouble-promotion -Wshadow"
echo "host: $cc $flags"
kind_id=0
for kind in smc pd pid; do
  $cc $flags -O2 -I"$work/fw_$kind" -c "$work/fw_$kind/quadsmc_control.c" -o "$work/control.o"
  $cc $flags -O2 -DEXPECT_KIND=$kind_id -I"$work/fw_$kind" "$work/main.c" "$work/control.o" -lm -o "$work/main_$kind"
  "$work/main_$kind"
  echo "host: $kind compiled warning-free and ran (hover thrust = m g)"
  kind_id=$((kind_id + 1))
done
cp -r "$work/fw_smc" "$work/fw"

# Schema mismatches must fail to compile.
if $cc $flags -DEXPECT_KIND=0 -DQUADSMC_EXPECTED_CONFIG_SCHEMA_VERSION=4 -I"$work/fw" -c "$work/main.c" -o /dev/null 2>/dev/null; then
  echo "FAIL: firmware expecting schema 4 compiled against schema 3"; exit 1
fi
mkdir "$work/other"
sed 's/#define QUADSMC_CONTROL_SCHEMA_VERSION 3/#define QUADSMC_CONTROL_SCHEMA_VERSION 4/' "$work/fw/quadsmc_control.h" > "$work/other/quadsmc_control.h"
cp "$work/fw/quadsmc_config.h" "$work/other/"
if $cc $flags -DEXPECT_KIND=0 -I"$work/other" -c "$work/main.c" -o /dev/null 2>/dev/null; then
  echo "FAIL: quadsmc_config.h compiled against a control header of schema 4"; exit 1
fi
echo "schema: mismatches fail to compile"

if ! command -v arm-none-eabi-gcc > /dev/null; then
  echo "SKIP: arm-none-eabi-gcc not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"
  exit 0
fi
arm="-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard"
echo "arm: arm-none-eabi-gcc $arm $flags -Os"
arm-none-eabi-gcc $arm $flags -Os -I"$work/fw" -c "$work/fw/quadsmc_control.c" -o "$work/control_arm.o"
for kind in smc pd pid; do
  arm-none-eabi-gcc $arm $flags -Os -DEXPECT_KIND=0 -I"$work/fw_$kind" -c "$work/main.c" -o "$work/main_arm_$kind.o"
done
arm-none-eabi-size "$work/control_arm.o"
arm-none-eabi-gcc $arm $flags -O2 -I"$work/fw" -c "$work/fw/quadsmc_control.c" -o "$work/control_arm_o2.o"
echo "-O2:"; arm-none-eabi-size "$work/control_arm_o2.o"
# The FPU must do the float math: no calls into soft-float or double helpers.
if arm-none-eabi-nm "$work/control_arm.o" | grep -E ' U __aeabi_(f|d)' ; then
  echo "FAIL: soft-float or double helpers referenced"; exit 1
fi
echo "arm: compiled warning-free, hardware single-precision only"
