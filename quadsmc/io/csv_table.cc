#include "quadsmc/io/csv_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>

#include "quadsmc/io/text_file.h"

namespace quadsmc::io {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double ParseCell(const std::string& cell, const std::string& path, int line, const std::string& field) {
  double v = 0.0;
  const char* b = cell.data();
  const char* e = cell.data() + cell.size();
  // from_chars rejects a leading '+', which some writers emit.
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
    throw InputError(path, line, field, "out of the range of a double, got '" + Excerpt(cell) + "'");
  }
  if (cell.empty() || r.ec != std::errc() || r.ptr != e) {
    throw InputError(path, line, field, "expected a number, got '" + Excerpt(cell) + "'");
  }
  if (!std::isfinite(v)) throw InputError(path, line, field, "must be finite, got '" + Excerpt(cell) + "'");
  return v;
}

bool IsNumber(const std::string& cell) {
  double probe = 0.0;
  const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), probe);
  return !cell.empty() && r.ec == std::errc() && r.ptr == cell.data() + cell.size();
}

}  // namespace

CsvTable ReadCsv(const std::string& path, const std::vector<std::string>& required) {
  std::istringstream in(ReadTextFile(path));
  CsvTable t;
  t.path = path;
  t.columns = required;
  std::string raw;
  int line_no = 0;
  std::vector<int> index;  // index[k] = position of required[k] in the file's header
  std::size_t n_cells = 0;
  bool have_header = false;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = Trim(raw);
    if (line.empty()) continue;  // blank lines (and a trailing newline) carry nothing
    const std::vector<std::string> cells = Split(line);
    if (!have_header) {
      have_header = true;
      n_cells = cells.size();
      if (IsNumber(cells[0])) {
        throw InputError(
            path, line_no, required.front(),
            "missing header row (first line is data; expected columns starting '" + required.front() + ",')");
      }
      std::set<std::string> seen;
      for (const auto& c : cells) {
        if (!seen.insert(c).second) throw InputError(path, line_no, Excerpt(c), "column appears twice in the header");
      }
      for (const auto& name : required) {
        const auto it = std::find(cells.begin(), cells.end(), name);
        if (it == cells.end()) {
          const std::string hint =
              line.find_first_of("\t;") != std::string::npos ? " (cells are separated by commas)" : "";
          throw InputError(path, line_no, name,
                           "required column is missing from the header '" + Excerpt(line) + "'" + hint);
        }
        index.push_back(static_cast<int>(it - cells.begin()));
      }
      continue;
    }
    if (cells.size() != n_cells) {
      throw InputError(path, line_no, "",
                       "expected " + std::to_string(n_cells) + " comma-separated cells as in the header, got " +
                           std::to_string(cells.size()) + " in '" + Excerpt(line) + "'");
    }
    std::vector<double> row(required.size());
    for (std::size_t k = 0; k < required.size(); ++k) row[k] = ParseCell(cells[index[k]], path, line_no, required[k]);
    t.rows.push_back(std::move(row));
    t.lines.push_back(line_no);
  }
  if (!have_header) throw InputError(path, 0, "", "empty file (expected a header row)");
  if (t.rows.empty()) throw InputError(path, line_no, "", "no data rows after the header");
  return t;
}

std::vector<std::string> CsvHeader(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::string raw;
  while (std::getline(in, raw)) {
    const std::string line = Trim(raw);
    if (!line.empty()) return Split(line);
  }
  return {};
}

void CheckTimeOrder(const CsvTable& t, TimeOrder order) {
  const std::string& name = t.columns.front();
  for (std::size_t i = 1; i < t.rows.size(); ++i) {
    const double now = t.rows[i][0], before = t.rows[i - 1][0];
    const bool backwards = now < before;
    const bool repeated = order == TimeOrder::kStrictlyIncreasing && now == before;
    if (!backwards && !repeated) continue;
    std::ostringstream s;
    s.precision(9);
    if (backwards) {
      s << "time goes backwards (" << now << " s after " << before << " s on line " << t.lines[i - 1] << ")";
    } else {
      s << "time does not advance (" << now << " s again, as on line " << t.lines[i - 1] << "): one row per time stamp";
    }
    throw InputError(t.path, t.lines[i], name, s.str());
  }
}

}  // namespace quadsmc::io
