// Bounded-memory statistics of a sweep: the Wilson interval of the pass rate,
// exact order statistics from a binary spill file, and streaming moments.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace quadsmc::sweep {

struct Interval {
  double lo{0.0}, hi{1.0};
};

/// Wilson score interval of a binomial proportion k / n at the normal quantile z
/// (1.959963984540054 for 95 %); n = 0 gives [0, 1].
Interval WilsonInterval(long k, long n, double z = 1.959963984540054);

/// The nearest-rank quantile's 1-based rank among n values: ceil(per_mille n / 1000), at least 1.
long NearestRank(long per_mille, long n);

/// Exact k-th smallest values (1-based ranks) of columns of a spill file: rows of
/// `row_width` native doubles. NaNs are skipped (the ranks count the others).
/// Radix selection in 8 passes over the file, 8 bits of the order-preserving
/// key per pass: memory is 256 counters per request, whatever the row count.
struct QuantileRequest {
  int column{0};
  long rank{1};
  double value{0.0};  ///< out
};
void SelectFromSpill(const std::string& path, int row_width, std::vector<QuantileRequest>* requests);

/// Streaming sums for the Pearson correlation of x with y (one pass, in order).
struct Correlation {
  long n{0};
  double sx{0.0}, sy{0.0}, sxx{0.0}, syy{0.0}, sxy{0.0};
  void Add(double x, double y);
  /// NaN when either variable is constant.
  double Value() const;
};

}  // namespace quadsmc::sweep
