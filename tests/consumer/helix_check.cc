// Simulates the built-in helix with an installed quadsmc and checks the tracking it must achieve.
// Exit code 0 when every check holds; one line per failed check otherwise.
#include <cstdio>

#include "quadsmc/core/simulator.h"
#include "quadsmc/io/scenario_io.h"

int main() {
  const quadsmc::Scenario scenario = quadsmc::io::ReadScenario("helix");
  const quadsmc::SimulationResult r = quadsmc::Simulate(scenario);
  int failures = 0;
  auto check = [&](bool ok, const char* what, double value) {
    std::printf("%s %s: %.6g\n", ok ? "ok  " : "FAIL", what, value);
    if (!ok) ++failures;
  };
  check(!r.diverged, "not diverged (diverged_at_s)", r.diverged_at_s);
  check(r.metrics.duration_s > scenario.duration_s - 1e-9, "ran the whole scenario [s]", r.metrics.duration_s);
  // The reference starts at (1, 0, 1) m and the vehicle at rest at the origin: the largest error in x
  // and z is that initial 1 m (it can only be larger by an overshoot); a convergent loop keeps any
  // overshoot small, so 1 % above the initial error is the bound.
  const auto& pos = r.metrics.position;
  check(pos[0].mae >= 1.0 - 1e-9 && pos[0].mae < 1.01, "MAE x [m] in [1, 1.01)", pos[0].mae);
  check(pos[2].mae >= 1.0 - 1e-9 && pos[2].mae < 1.01, "MAE z [m] in [1, 1.01)", pos[2].mae);
  // The SMC cascade converges within about 4 s and then tracks the helix to well under a millimetre;
  // over the second half (10-20 s) a 1 mm RMS bound leaves room for compiler and libm differences while
  // still failing for any loop that does not converge (a PD-like steady lag on this helix is centimetres).
  const char* axes[] = {"RMS x 2nd half [m] < 1e-3", "RMS y 2nd half [m] < 1e-3", "RMS z 2nd half [m] < 1e-3"};
  for (int i = 0; i < 3; ++i) check(pos[i].rms_last_half < 1e-3, axes[i], pos[i].rms_last_half);
  return failures == 0 ? 0 : 1;
}
