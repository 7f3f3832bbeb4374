#include "quadsmc/io/plots.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "quadsmc/io/atomic_file.h"

extern char** environ;

namespace quadsmc::io {
namespace {

// Writes all of `text` to `fd`; false if the reader went away. SIGPIPE is
// blocked on this thread meanwhile (and a pending one consumed), so that a
// gnuplot that exits early cannot kill the program.
bool WriteAllNoSigpipe(int fd, const std::string& text) {
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  bool ok = true;
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (!ok) {
    const timespec zero{0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return ok;
}

std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

}  // namespace

std::string RunGnuplot(const std::string& dir, const std::string& script_name, const std::string& script) {
  namespace fs = std::filesystem;
  try {
    WriteFileAtomic((fs::path(dir) / script_name).string(), script);
  } catch (const std::exception& e) {
    return e.what();
  }
  int in_pipe[2], err_pipe[2];
  if (::pipe2(in_pipe, O_CLOEXEC) != 0) return std::string("cannot start gnuplot: ") + std::strerror(errno);
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(in_pipe[0]);
    ::close(in_pipe[1]);
    return std::string("cannot start gnuplot: ") + std::strerror(errno);
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in_pipe[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  char arg0[] = "gnuplot";
  char* argv[] = {arg0, nullptr};
  pid_t pid = 0;
  const int spawn_error = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(in_pipe[0]);
  ::close(err_pipe[1]);
  if (spawn_error != 0) {
    ::close(in_pipe[1]);
    ::close(err_pipe[0]);
    return spawn_error == ENOENT ? "gnuplot not found; no figures drawn"
                                 : std::string("cannot start gnuplot: ") + std::strerror(spawn_error);
  }
  // The script is small (a few kB, below the pipe's buffer), so writing it
  // before reading stderr cannot deadlock.
  WriteAllNoSigpipe(in_pipe[1], script);
  ::close(in_pipe[1]);
  std::string err;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(err_pipe[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (err.size() < 65536) err.append(buf, static_cast<std::size_t>(n));
  }
  ::close(err_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  // posix_spawnp reports a missing program as exit status 127 of the child
  // on some C libraries rather than as ENOENT.
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && err.empty()) return "gnuplot not found; no figures drawn";
  const std::string first = FirstLine(err);
  return "gnuplot failed" + (first.empty() ? std::string() : ": " + first) + "; figures may be missing";
}

std::string WriteSimulationPlots(const std::string& dir, const std::string& title, bool attitude_only) {
  // Column numbers follow the header of LogToCsv (quadsmc/io/results_io.cc).
  std::string gp = R"(set datafile separator ','
set terminal pngcairo size 1200,900 font ',10'
set grid
set key autotitle columnhead
)";
  std::string quoted;  // gnuplot's single-quoted string: a quote is written twice
  for (const char c : title) quoted += c == '\'' ? std::string("''") : std::string(1, c);
  gp += "title_text = '" + quoted + "'\n";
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
set multiplot layout 2,1 title title_text.': SMC sliding variables (zero for PD, PID)'
set ylabel 's (outer) [m/s]'; plot 'log.csv' using 1:20 with lines title 's_1', '' using 1:21 with lines title 's_2', '' using 1:22 with lines title 's_3'
set ylabel 's (inner) [rad/s]'; set xlabel 't [s]'; plot 'log.csv' using 1:23 with lines title 's_1', '' using 1:24 with lines title 's_2', '' using 1:25 with lines title 's_3'
unset multiplot; unset xlabel
set output 'inputs.png'
set multiplot layout 2,1 title title_text.': inputs'
set ylabel 'u1 = T [N]'; plot 'log.csv' using 1:30 with lines title 'u1'
set ylabel 'M_B [N m]'; set xlabel 't [s]'; plot 'log.csv' using 1:31 with lines title 'u2', '' using 1:32 with lines title 'u3', '' using 1:33 with lines title 'u4'
unset multiplot
)";
  return RunGnuplot(dir, "plots.gp", gp);
}

}  // namespace quadsmc::io
