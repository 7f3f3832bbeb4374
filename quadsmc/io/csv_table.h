// The one CSV reader of io/: a header row naming the columns, then rows of
// numbers, every error one line naming file, line and column.
#pragma once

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

/// Reads `path` (UTF-8 with or without a byte-order mark, LF or CRLF line ends,
/// blank lines skipped, spaces around cells ignored). Throws InputError for an
/// empty file, a missing header, a required column missing or a column named
/// twice, a row with a different number of cells than the header, a cell that
/// is not a finite decimal number, and a file without data rows.
CsvTable ReadCsv(const std::string& path, const std::vector<std::string>& required);

/// The cells of the header row (empty when the file has no non-blank line).
std::vector<std::string> CsvHeader(const std::string& path);

/// How the first column (time [s]) must progress from row to row.
enum class TimeOrder {
  kNonDecreasing,       ///< equal times allowed (several ranges measured at once)
  kStrictlyIncreasing,  ///< one sample per time stamp (a repeated row is a logger fault)
};

/// Throws InputError at the first row whose time (column 0) breaks `order`.
void CheckTimeOrder(const CsvTable& t, TimeOrder order);

}  // namespace quadsmc::io
