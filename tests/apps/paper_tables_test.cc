// The paper's printed tables live in data/paper/xia2017_tables.yaml; `reproduce` reads them.
#include "apps/paper_tables.h"

#include <gtest/gtest.h>

#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"

namespace quadsmc::apps {
namespace {

TEST(PaperTables, BuiltInTablesHoldEveryCaseOnce) {
  const PaperTables t = ReadPaperTables();
  ASSERT_EQ(t.table2.size(), 4u);
  ASSERT_EQ(t.table3.size(), 4u);
  for (int c : {1, 2}) {
    for (const char* ctrl : {"pd", "smc"}) {
      EXPECT_NO_THROW(t.Helix(c, ctrl));
      EXPECT_NO_THROW(t.Experiment(c, ctrl));
    }
  }
  EXPECT_THROW(t.Helix(3, "smc"), std::out_of_range);
}

// The built-in paper_smc inner loop is Table 2 Case 2 (docs/reproduction.md): the two files must
// agree exactly, or `reproduce` would compare the paper's table with other gains than it says.
TEST(PaperTables, Table2Case2IsThePaperSmcInnerLoop) {
  const PaperTables t = ReadPaperTables();
  const SmcGains g = std::get<SmcGains>(io::ReadGainsFile("paper_smc").gains);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(g.inner.beta[i], t.table2[1].beta);
    EXPECT_EQ(g.inner.lambda[i], t.table2[1].lambda);
    EXPECT_EQ(g.inner.gamma[i], t.table2[1].gamma);
  }
}

TEST(PaperTables, MalformedRowNamesItsField) {
  const std::string text = R"(schema: quadsmc.paper_tables/1
table2:
  - {case: 1, beta: 10, lambda: 1, gamma: 0.1}
  - {case: 2, beta: 10, lambda: 5, gamma: 0.1}
  - {case: 3, beta: 10, lambda: -1, gamma: 1}
  - {case: 4, beta: 12, lambda: 1, gamma: 0.1}
)";
  try {
    ParsePaperTables(text, "tables.yaml");
    FAIL() << "a negative gain was accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tables.yaml:5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("table2[2].lambda"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadsmc::apps
