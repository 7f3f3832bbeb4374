// The one CSV reader of io/: a header row naming the columns, then rows of
// numbers, every error one line naming file, line and column.
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "quadsmc/io/input_error.h"

namespace quadsmc::io {

/// A parsed CSV file: the columns a caller asked for, row by row, with the
/// 1-based line of each row. Extra columns are allowed (a format may be
/// extended freely) and skipped; the columns may come in any order.
struct CsvTable {
  std::string path;
  std::vector<std::string> columns;       ///< requested names, in request order
  std::vector<std::vector<double>> rows;  ///< rows[i][k] = value of columns[k]
  std::vector<int> lines;                 ///< 1-based line of rows[i]
};

/// How the first column (time [s]) must progress from row to row.
enum class TimeOrder {
  kNonDecreasing,       ///< equal times allowed (several ranges measured at once)
  kStrictlyIncreasing,  ///< one sample per time stamp (a repeated row is a logger fault)
};

/// The same file read one row at a time, for logs too long to hold: only the
/// current row is in memory. The same checks and messages as ReadCsv, each at
/// the row that breaks it; with `order`, also CheckTimeOrder's, row by row.
class CsvRowReader {
 public:
  /// Opens `path` and reads its header. @throws InputError as ReadCsv does.
  CsvRowReader(const std::string& path, const std::vector<std::string>& required);
  CsvRowReader(const std::string& path, const std::vector<std::string>& required, TimeOrder order);

  /// Reads the next data row; false at the end of the file.
  /// @throws InputError for a bad row, and at the end for a file without data rows.
  bool Next();

  /// The current row: row()[k] = value of required[k].
  const std::vector<double>& row() const { return row_; }
  /// 1-based line of the current row.
  int line() const { return line_no_; }
  const std::string& path() const { return path_; }

 private:
  void ReadHeader();
  void CheckTime();

  std::string path_;
  std::vector<std::string> required_;
  bool check_time_{false};
  TimeOrder order_{TimeOrder::kNonDecreasing};
  std::ifstream in_;
  std::string raw_;
  std::vector<std::string> cells_;
  std::vector<int> index_;  // index_[k] = position of required_[k] in the file's header
  std::size_t n_cells_{0};
  std::vector<double> row_;
  int line_no_{0};
  long rows_{0};
  double previous_t_{0.0};
  int previous_line_{0};
};

/// An upper bound on the data rows of `path` with at least `min_cells` cells:
/// its lines with at least min_cells - 1 commas, from one pass over the bytes,
/// for a caller that reserves before streaming the rows in (a file of blank or
/// junk lines reserves nothing). 0 when the file cannot be read.
std::size_t CsvRowCountBound(const std::string& path, std::size_t min_cells);

/// Reads `path` (UTF-8 with or without a byte-order mark, LF or CRLF line ends,
/// blank lines skipped, spaces around cells ignored). Throws InputError for an
/// empty file, a missing header, a required column missing or a column named
/// twice, a row with a different number of cells than the header, a cell that
/// is not a finite decimal number, and a file without data rows.
CsvTable ReadCsv(const std::string& path, const std::vector<std::string>& required);

/// The cells of the header row (empty when the file has no non-blank line).
std::vector<std::string> CsvHeader(const std::string& path);

/// Throws InputError at the first row whose time (column 0) breaks `order`.
void CheckTimeOrder(const CsvTable& t, TimeOrder order);

}  // namespace quadsmc::io
