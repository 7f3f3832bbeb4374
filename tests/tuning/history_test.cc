#include "quadsmc/tuning/history.h"
#include "tests/common/random_states.h"
#include "tests/common/temp_root.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace quadsmc::tuning {
namespace {

TEST(History, RoundTripIsBitExactAndRefusesAnotherConfig) {
  const auto path = (quadsmc::test::FreshTempDir("history") / "history.txt").string();
  estimation::Rng rng(9);
  const auto n = [&rng] { return quadsmc::test::NormalWith(rng, 1e3); };
  std::vector<HistoryEntry> written;
  {
    HistoryWriter w(path, 0x1234, false);
    for (int i = 0; i < 50; ++i) {
      HistoryEntry e;
      for (int k = 0; k < 4; ++k) e.u.push_back(n() * std::pow(10.0, k - 8));  // tiny and large values
      e.value.objective = n();
      e.value.constraints = {n(), -std::abs(n())};
      w.Append(e);
      written.push_back(e);
    }
  }
  // A line cut by an interruption is skipped, not misread.
  {
    std::ofstream f(path, std::ios::app);
    f << "0x1.8p+0 2 0x1p+0";
  }
  const EvaluationCache cache = ReadHistory(path, 0x1234);
  ASSERT_EQ(cache.size(), written.size());
  for (const HistoryEntry& e : written) {
    const auto it = cache.find(e.u);  // exact key: hex floats lose no bit
    ASSERT_NE(it, cache.end());
    EXPECT_EQ(it->second.objective, e.value.objective);
    EXPECT_EQ(it->second.constraints, e.value.constraints);
  }
  EXPECT_THROW(ReadHistory(path, 0x1235), std::runtime_error);
  std::filesystem::remove(path);
}

TEST(History, HashIsFnv1a64) {
  // Reference values of FNV-1a 64: the empty string is the offset basis; "a" from the spec's test vectors.
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(HashHex(0xabcull), "0000000000000abc");
}

}  // namespace
}  // namespace quadsmc::tuning
