// One temporary folder per test process, removed when the program ends.
//
// Every folder a test writes lives under a root named after its process: the same tests run at the
// same time from another build tree or another ctest (a shared machine, CI jobs) must not share
// folders. With one fixed /tmp name they did: one run's kill test saw the other's live staging
// folders and flagged them, and removed the other's inputs under it.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace quadsmc::test {

/// `testing::TempDir()/quadsmc_test_<pid>`: this process's own root.
inline const std::filesystem::path& TempRoot() {
  static const std::filesystem::path root =
      std::filesystem::path(testing::TempDir()) / ("quadsmc_test_" + std::to_string(::getpid()));
  return root;
}

/// A fresh, empty folder `name` under `TempRoot()`.
inline std::filesystem::path FreshTempDir(const std::string& name) {
  const std::filesystem::path d = TempRoot() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// Removes the process's root once every test has run (registered below, once per program).
class RemoveTempRoot : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(TempRoot(), ec);
  }
};

inline testing::Environment* const kRemoveTempRoot = testing::AddGlobalTestEnvironment(new RemoveTempRoot);

}  // namespace quadsmc::test
