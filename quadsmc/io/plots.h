// Figures like Figures 4-7 of Xia et al. 2017, drawn by gnuplot from log.csv.
#pragma once

#include <string>

namespace quadsmc::io {

/// Runs gnuplot in `dir` with `script` on its standard input (a pipe; no
/// shell, so paths need no quoting). The script is also kept as `dir/script_name`
/// so that a user can redraw the figures. Returns "" on success, else a
/// one-line warning (gnuplot not installed, or its first error line); never
/// throws: figures are an extra.
std::string RunGnuplot(const std::string& dir, const std::string& script_name, const std::string& script);

/// Writes plots.gp next to log.csv in `dir` and runs gnuplot on it, which
/// writes position.png, errors.png, attitude.png, sliding.png, inputs.png and
/// path3d.png. Returns "" on success, else why no plots were made (gnuplot
/// missing or failing); plots are an extra, so this never throws.
std::string WriteSimulationPlots(const std::string& dir, const std::string& title, bool attitude_only);

}  // namespace quadsmc::io
