// `quadsmc reproduce`: every simulation of Section 4 of Xia et al. 2017, with
// the paper's printed values beside ours (Tables 3 and 4), and the Section 5.2
// experiment on estimated state (Table 7).
#pragma once

#include <iosfwd>
#include <string>

#include "apps/command.h"

namespace quadsmc::apps {

struct ReproduceOptions {
  std::string out_dir;          ///< optional: reproduce.md and one folder per run
  bool printed_eq35{false};     ///< also run Table 3 with the improper printed eq. (35)
  bool plots{false};
};

int RunReproduce(const ReproduceOptions& options, std::ostream& out);
Command AddReproduceCommand(CLI::App& app);

}  // namespace quadsmc::apps
