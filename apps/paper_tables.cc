#include "apps/paper_tables.h"

#include <stdexcept>

#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::apps {
namespace {

std::array<double, 3> Triple(io::YamlMap& m, const std::string& key) {
  const Eigen::Vector3d v = m.GetVec3(key);
  return {v[0], v[1], v[2]};
}

// Calls row(map) for each entry of the list `key`, after checking that it holds `count` entries
// numbered 1..count in `case` order when `numbered`.
template <class Row>
void ForEach(io::YamlMap& root, const std::string& key, std::size_t count, Row row) {
  const YAML::Node list = root.GetSequence(key);
  if (!list.IsSequence() || list.size() != count) {
    root.Fail(key, "expected a list of " + std::to_string(count) + " rows");
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    io::YamlMap m(list[i], root.file(), root.FieldPath(key) + "[" + std::to_string(i) + "]");
    row(m);
    m.Finish();
  }
}

int CaseNumber(io::YamlMap& m, int lo, int hi) {
  const int c = m.GetInt("case");
  if (c < lo || c > hi) m.Fail("case", "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  return c;
}

}  // namespace

const PaperHelixRow& PaperTables::Helix(int case_number, const std::string& controller) const {
  for (const PaperHelixRow& r : table4) {
    if (r.case_number == case_number && r.controller == controller) return r;
  }
  throw std::out_of_range("no Table 4 row for case " + std::to_string(case_number) + " " + controller);
}

const PaperExperimentRow& PaperTables::Experiment(int case_number, const std::string& controller) const {
  for (const PaperExperimentRow& r : table7) {
    if (r.case_number == case_number && r.controller == controller) return r;
  }
  throw std::out_of_range("no Table 7 row for case " + std::to_string(case_number) + " " + controller);
}

PaperTables ParsePaperTables(const std::string& yaml_text, const std::string& name) {
  io::YamlMap root(io::LoadYamlString(yaml_text, name), name, "");
  if (root.GetString("schema") != "quadsmc.paper_tables/1") root.Fail("schema", "expected quadsmc.paper_tables/1");
  PaperTables t;
  ForEach(root, "table2", 4, [&](io::YamlMap& m) {
    if (CaseNumber(m, 1, 4) != static_cast<int>(t.table2.size()) + 1) m.Fail("case", "cases must be 1..4 in order");
    t.table2.push_back({m.GetPositive("beta"), m.GetPositive("lambda"), m.GetPositive("gamma")});
  });
  ForEach(root, "table3", 4, [&](io::YamlMap& m) {
    if (CaseNumber(m, 1, 4) != static_cast<int>(t.table3.size()) + 1) m.Fail("case", "cases must be 1..4 in order");
    t.table3.push_back({Triple(m, "iae_eR"), Triple(m, "ise_eR"), Triple(m, "isci_u")});
  });
  ForEach(root, "table4", 4, [&](io::YamlMap& m) {
    const int c = CaseNumber(m, 1, 2);
    const std::string ctrl = m.GetChoice("controller", {"pd", "smc"}, "");
    t.table4.push_back({c, ctrl, Triple(m, "mae_m"), Triple(m, "iae_ms"), Triple(m, "ise_m2s")});
  });
  ForEach(root, "table7", 4, [&](io::YamlMap& m) {
    const int c = CaseNumber(m, 1, 2);
    const std::string ctrl = m.GetChoice("controller", {"pd", "smc"}, "");
    t.table7.push_back({c, ctrl, Triple(m, "settle_s"), Triple(m, "min_m"), Triple(m, "max_m"),
                        Triple(m, "within_pct"), Triple(m, "std_m")});
  });
  root.Finish();
  return t;
}

PaperTables ReadPaperTables() {
  const std::string name = "data/paper/xia2017_tables.yaml";
  const std::optional<std::string> text = io::EmbeddedFile("paper", "xia2017_tables");
  if (!text) throw std::logic_error(name + " is not compiled into this program");
  return ParsePaperTables(*text, name);
}

}  // namespace quadsmc::apps
