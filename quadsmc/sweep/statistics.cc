#include "quadsmc/sweep/statistics.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

namespace quadsmc::sweep {

Interval WilsonInterval(long k, long n, double z) {
  if (n <= 0) return {};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

long NearestRank(long per_mille, long n) {
  const long r = (per_mille * n + 999) / 1000;
  return r < 1 ? 1 : r;
}

namespace {

// Maps a double to an unsigned key with the same order (negatives reversed).
std::uint64_t Key(double x) {
  const std::uint64_t b = std::bit_cast<std::uint64_t>(x);
  return (b >> 63) ? ~b : (b | (std::uint64_t{1} << 63));
}
double FromKey(std::uint64_t k) {
  const std::uint64_t b = (k >> 63) ? (k & ~(std::uint64_t{1} << 63)) : ~k;
  return std::bit_cast<double>(b);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

void SelectFromSpill(const std::string& path, int row_width, std::vector<QuantileRequest>* requests) {
  struct State {
    std::uint64_t prefix{0};
    long remaining{0};
    std::vector<long> hist = std::vector<long>(256, 0);
  };
  std::vector<State> st(requests->size());
  for (std::size_t i = 0; i < st.size(); ++i) st[i].remaining = (*requests)[i].rank;
  constexpr std::size_t kRows = 4096;
  std::vector<double> block(kRows * static_cast<std::size_t>(row_width));
  for (int pass = 0; pass < 8; ++pass) {
    const int known_bits = 8 * pass;
    const int shift = 56 - known_bits;
    std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
    if (!f) throw std::runtime_error("cannot read " + path);
    for (State& s : st) std::fill(s.hist.begin(), s.hist.end(), 0);
    for (;;) {
      const std::size_t got = std::fread(block.data(), sizeof(double) * row_width, kRows, f.get());
      for (std::size_t r = 0; r < got; ++r) {
        const double* row = block.data() + r * row_width;
        for (std::size_t i = 0; i < st.size(); ++i) {
          const double x = row[(*requests)[i].column];
          if (std::isnan(x)) continue;
          const std::uint64_t k = Key(x);
          if (known_bits > 0 && (k >> (64 - known_bits)) != st[i].prefix) continue;
          ++st[i].hist[(k >> shift) & 0xff];
        }
      }
      if (got < kRows) break;
    }
    for (State& s : st) {
      int b = 0;
      while (b < 255 && s.remaining > s.hist[b]) s.remaining -= s.hist[b++];
      s.prefix = (s.prefix << 8) | static_cast<std::uint64_t>(b);
    }
  }
  for (std::size_t i = 0; i < st.size(); ++i) (*requests)[i].value = FromKey(st[i].prefix);
}

void Correlation::Add(double x, double y) {
  ++n;
  sx += x;
  sy += y;
  sxx += x * x;
  syy += y * y;
  sxy += x * y;
}

double Correlation::Value() const {
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const double nn = static_cast<double>(n);
  const double vx = sxx - sx * sx / nn, vy = syy - sy * sy / nn;
  if (!(vx > 0.0) || !(vy > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return (sxy - sx * sy / nn) / std::sqrt(vx * vy);
}

}  // namespace quadsmc::sweep
