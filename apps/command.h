// A sub-command of `quadsmc`: its CLI11 parser and the function that runs it.
#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace quadsmc::apps {

struct Command {
  CLI::App* parser{nullptr};
  std::function<int()> run;
};

}  // namespace quadsmc::apps
