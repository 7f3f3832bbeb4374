// A sub-command of `quadsmc`: its CLI11 parser and the function that runs it,
// and the exit-code contract that every sub-command shares (docs/cli.md).
#pragma once

#include <functional>
#include <iosfwd>

namespace CLI {
class App;
}

namespace quadsmc::apps {

/// Exit codes, the same for every sub-command.
enum ExitCode : int {
  kExitSuccess = 0,      ///< the command did its job
  kExitFailure = 1,      ///< anything else: an internal error, an output that cannot be written, an interrupted run
  kExitBadInput = 2,     ///< bad input; one line `file:line: field 'name': reason` on stderr
  kExitCheckFailed = 3,  ///< a result that fails its own check (tune verdict fail, export verification fail)
};

/// The text every `--help` ends with.
inline constexpr const char* kExitCodeHelp =
    "Exit codes: 0 success; 1 anything else (internal error, output not writable, interrupted); 2 bad input "
    "(one line 'file:line: field 'name': reason' on stderr); 3 a result that fails its own check. Outputs appear "
    "all together or not at all.";

struct Command {
  CLI::App* parser{nullptr};
  /// Returns kExitSuccess or kExitCheckFailed; throws on bad input or failure.
  std::function<int()> run;
};

/// Runs `run` and maps what it throws onto the exit codes: io::InputError and
/// the command line's own errors -> kExitBadInput, firmware::ExportRefused ->
/// kExitCheckFailed, any other exception -> kExitFailure; one line on `err`.
int RunWithExitCodes(const std::function<int()>& run, std::ostream& err);

/// The whole program: parses `argv`, runs the chosen sub-command, returns its
/// exit code. Help goes to `out`, errors to `err`.
int Main(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace quadsmc::apps
