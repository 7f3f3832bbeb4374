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

// The cells of a line between commas, each trimmed ("a,b," has three cells, the last empty).
void Split(const std::string& line, std::vector<std::string>* out) {
  out->clear();
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = line.find(',', begin);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    out->push_back(Trim(line.substr(begin, end - begin)));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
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

std::string TimeOrderMessage(double now, double before, int before_line) {
  std::ostringstream s;
  s.precision(9);
  if (now < before) {
    s << "time goes backwards (" << now << " s after " << before << " s on line " << before_line << ")";
  } else {
    s << "time does not advance (" << now << " s again, as on line " << before_line << "): one row per time stamp";
  }
  return s.str();
}

bool BreaksOrder(double now, double before, TimeOrder order) {
  return now < before || (order == TimeOrder::kStrictlyIncreasing && now == before);
}

}  // namespace

CsvRowReader::CsvRowReader(const std::string& path, const std::vector<std::string>& required)
    : path_(path), required_(required), in_(OpenTextFile(path)), row_(required.size()) {
  ReadHeader();
}

CsvRowReader::CsvRowReader(const std::string& path, const std::vector<std::string>& required, TimeOrder order)
    : CsvRowReader(path, required) {
  check_time_ = true;
  order_ = order;
}

void CsvRowReader::ReadHeader() {
  while (std::getline(in_, raw_)) {
    ++line_no_;
    const std::string line = Trim(raw_);
    if (line.empty()) continue;  // blank lines carry nothing
    Split(line, &cells_);
    n_cells_ = cells_.size();
    if (IsNumber(cells_[0])) {
      throw InputError(
          path_, line_no_, required_.front(),
          "missing header row (first line is data; expected columns starting '" + required_.front() + ",')");
    }
    std::set<std::string> seen;
    for (const auto& c : cells_) {
      if (!seen.insert(c).second) throw InputError(path_, line_no_, Excerpt(c), "column appears twice in the header");
    }
    for (const auto& name : required_) {
      const auto it = std::find(cells_.begin(), cells_.end(), name);
      if (it == cells_.end()) {
        const std::string hint =
            line.find_first_of("\t;") != std::string::npos ? " (cells are separated by commas)" : "";
        throw InputError(path_, line_no_, name,
                         "required column is missing from the header '" + Excerpt(line) + "'" + hint);
      }
      index_.push_back(static_cast<int>(it - cells_.begin()));
    }
    return;
  }
  if (in_.bad()) throw InputError(path_, 0, "", "read error");
  throw InputError(path_, 0, "", "empty file (expected a header row)");
}

bool CsvRowReader::Next() {
  while (std::getline(in_, raw_)) {
    ++line_no_;
    const std::string line = Trim(raw_);
    if (line.empty()) continue;  // blank lines (and a trailing newline) carry nothing
    Split(line, &cells_);
    if (cells_.size() != n_cells_) {
      throw InputError(path_, line_no_, "",
                       "expected " + std::to_string(n_cells_) + " comma-separated cells as in the header, got " +
                           std::to_string(cells_.size()) + " in '" + Excerpt(line) + "'");
    }
    for (std::size_t k = 0; k < required_.size(); ++k) {
      row_[k] = ParseCell(cells_[index_[k]], path_, line_no_, required_[k]);
    }
    if (check_time_) CheckTime();
    ++rows_;
    return true;
  }
  if (in_.bad()) throw InputError(path_, 0, "", "read error");
  if (rows_ == 0) throw InputError(path_, line_no_, "", "no data rows after the header");
  return false;
}

void CsvRowReader::CheckTime() {
  const double now = row_[0];
  if (rows_ > 0 && BreaksOrder(now, previous_t_, order_)) {
    throw InputError(path_, line_no_, required_.front(), TimeOrderMessage(now, previous_t_, previous_line_));
  }
  previous_t_ = now;
  previous_line_ = line_no_;
}

std::size_t CsvRowCountBound(const std::string& path, std::size_t min_cells) {
  std::ifstream in(path, std::ios::binary);
  const std::size_t min_commas = min_cells > 0 ? min_cells - 1 : 0;
  std::size_t rows = 0, commas = 0;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      if (buffer[i] == ',') {
        ++commas;
      } else if (buffer[i] == '\n') {
        rows += commas >= min_commas ? 1 : 0;
        commas = 0;
      }
    }
  }
  return rows + (commas >= min_commas && commas > 0 ? 1 : 0);
}

CsvTable ReadCsv(const std::string& path, const std::vector<std::string>& required) {
  CsvRowReader reader(path, required);
  CsvTable t;
  t.path = path;
  t.columns = required;
  while (reader.Next()) {
    t.rows.push_back(reader.row());
    t.lines.push_back(reader.line());
  }
  return t;
}

std::vector<std::string> CsvHeader(const std::string& path) {
  std::ifstream in = OpenTextFile(path);
  std::string raw;
  std::vector<std::string> cells;
  while (std::getline(in, raw)) {
    const std::string line = Trim(raw);
    if (!line.empty()) {
      Split(line, &cells);
      return cells;
    }
  }
  return {};
}

void CheckTimeOrder(const CsvTable& t, TimeOrder order) {
  for (std::size_t i = 1; i < t.rows.size(); ++i) {
    const double now = t.rows[i][0], before = t.rows[i - 1][0];
    if (BreaksOrder(now, before, order)) {
      throw InputError(t.path, t.lines[i], t.columns.front(), TimeOrderMessage(now, before, t.lines[i - 1]));
    }
  }
}

}  // namespace quadsmc::io
