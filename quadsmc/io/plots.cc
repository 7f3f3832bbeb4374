#include "quadsmc/io/plots.h"

#include <cstdlib>
#include <filesystem>

#include "quadsmc/io/atomic_file.h"

namespace quadsmc::io {

std::string WriteSimulationPlots(const std::string& dir, const std::string& title, bool attitude_only) {
  namespace fs = std::filesystem;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "gnuplot not found; no plots written";
  // Column numbers follow the header of LogToCsv (quadsmc/io/results_io.cc).
  std::string gp = R"(set datafile separator ','
set terminal pngcairo size 1200,900 font ',10'
set grid
set key autotitle columnhead
)";
  gp += "title_text = '" + title + "'\n";
  if (!attitude_only) {
    gp += R"(set output 'position.png'
set multiplot layout 3,1 title title_text.': position vs reference'
set ylabel 'x [m]'; plot 'log.csv' using 1:2 with lines lw 2 title 'x', '' using 1:5 with lines dt 2 title 'x_d'
set ylabel 'y [m]'; plot 'log.csv' using 1:3 with lines lw 2 title 'y', '' using 1:6 with lines dt 2 title 'y_d'
set ylabel 'z [m]'; set xlabel 't [s]'; plot 'log.csv' using 1:4 with lines lw 2 title 'z', '' using 1:7 with lines dt 2 title 'z_d'
unset multiplot; unset xlabel
set output 'errors.png'
set multiplot layout 2,1 title title_text.': tracking errors'
set ylabel 'e_p = p_d - p [m]'; plot 'log.csv' using 1:11 with lines title 'e_x', '' using 1:12 with lines title 'e_y', '' using 1:13 with lines title 'e_z'
set ylabel 'e_w [rad/s]'; set xlabel 't [s]'; plot 'log.csv' using 1:17 with lines title 'e_w1', '' using 1:18 with lines title 'e_w2', '' using 1:19 with lines title 'e_w3'
unset multiplot; unset xlabel
set output 'path3d.png'
set xlabel 'x [m]'; set ylabel 'y [m]'; set zlabel 'z [m]'
set title title_text.': 3-D path'
splot 'log.csv' using 2:3:4 with lines lw 2 title 'actual', '' using 5:6:7 with lines dt 2 title 'desired'
unset title; unset xlabel; unset zlabel
)";
  }
  gp += R"(set output 'attitude.png'
set multiplot layout 2,1 title title_text.': attitude'
set ylabel 'e_R [-]'; plot 'log.csv' using 1:14 with lines title 'e_R1', '' using 1:15 with lines title 'e_R2', '' using 1:16 with lines title 'e_R3'
set ylabel 'tilt [deg]'; set xlabel 't [s]'; plot 'log.csv' using 1:38 with lines title 'tilt'
unset multiplot; unset xlabel
set output 'sliding.png'
set multiplot layout 2,1 title title_text.': sliding variables'
set ylabel 's (outer) [m/s]'; plot 'log.csv' using 1:20 with lines title 's_1', '' using 1:21 with lines title 's_2', '' using 1:22 with lines title 's_3'
set ylabel 's (inner) [rad/s]'; set xlabel 't [s]'; plot 'log.csv' using 1:23 with lines title 's_1', '' using 1:24 with lines title 's_2', '' using 1:25 with lines title 's_3'
unset multiplot; unset xlabel
set output 'inputs.png'
set multiplot layout 2,1 title title_text.': inputs'
set ylabel 'u1 = T [N]'; plot 'log.csv' using 1:30 with lines title 'u1'
set ylabel 'M_B [N m]'; set xlabel 't [s]'; plot 'log.csv' using 1:31 with lines title 'u2', '' using 1:32 with lines title 'u3', '' using 1:33 with lines title 'u4'
unset multiplot
)";
  try {
    WriteFileAtomic((fs::path(dir) / "plots.gp").string(), gp);
  } catch (const std::exception& e) {
    return e.what();
  }
  const std::string cmd = "cd '" + dir + "' && gnuplot plots.gp >/dev/null 2>gnuplot.err && rm -f gnuplot.err";
  if (std::system(cmd.c_str()) != 0) return "gnuplot failed; see " + (fs::path(dir) / "gnuplot.err").string();
  return "";
}

}  // namespace quadsmc::io
