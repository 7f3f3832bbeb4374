// The search space of the tuner: which gains move, how they are tied across
// axes, their bounds, and the map between search coordinates and gains.
#pragma once

#include <string>
#include <vector>

#include "quadsmc/core/scenario.h"

namespace quadsmc::tuning {

/// Which components of a 3-vector gain one search parameter sets.
/// Outer-loop gains are per world axis (x, y, z); inner-loop gains per body
/// axis (roll, pitch, yaw), so "xy" ties x = y or roll = pitch.
enum class AxisSet { kAll, kXY, kX, kY, kZ };

struct GainParameter {
  std::string gain;            ///< "outer.c", "inner.beta", "inner.epsilon", "outer.kp", ...
  AxisSet axes{AxisSet::kAll};
  double lower{0.0};           ///< bound in gain units; > 0 on a log scale
  double upper{0.0};
  bool log_scale{true};        ///< search log(gain) instead of gain

  /// "outer.c[xy]", "inner.epsilon".
  std::string Label() const;
};

/// Gain names of a controller kind ("smc", "pd", "pid") as the config spells them; empty for an unknown kind.
std::vector<std::string> GainNames(const std::string& controller);
/// True for the scalar gain inner.epsilon (only AxisSet::kAll is allowed).
bool IsScalarGain(const std::string& name);
/// Parses "all", "xy", "x", "y", "z" (also "roll_pitch", "roll", "pitch", "yaw").
bool ParseAxisSet(const std::string& text, AxisSet* out);
std::string AxisSetName(AxisSet a);

/// Maps a vector u of search coordinates onto gains. Gains not listed stay at
/// the start values (frozen). Tied axes take the geometric mean of the start
/// values as their start. Throws std::invalid_argument for an unknown gain, an
/// axis given twice, or bounds that are empty or (log scale) not positive.
class ParameterSpace {
 public:
  ParameterSpace(ControllerGains start, std::vector<GainParameter> parameters);

  int size() const { return static_cast<int>(parameters_.size()); }
  const std::vector<GainParameter>& parameters() const { return parameters_; }
  const ControllerGains& start_gains() const { return start_; }

  std::vector<double> lower() const;  ///< search coordinates
  std::vector<double> upper() const;
  /// The start gains in search coordinates, clamped into the bounds.
  std::vector<double> start() const;
  /// True when a start value lay outside its bounds and was clamped.
  bool start_was_clamped() const { return clamped_; }

  /// Gain value of parameter i from a search coordinate, and back.
  double ToValue(int i, double u) const;
  double ToCoordinate(int i, double value) const;
  std::vector<double> ToValues(const std::vector<double>& u) const;
  std::vector<double> ToCoordinates(const std::vector<double>& values) const;

  ControllerGains ToGains(const std::vector<double>& u) const;
  /// Current values of the parameters in a gains set (geometric mean over tied axes).
  std::vector<double> ValuesOf(const ControllerGains& g) const;

 private:
  const ControllerGains start_;
  const std::vector<GainParameter> parameters_;
  bool clamped_{false};
};

}  // namespace quadsmc::tuning
