// Markdown report of a survey calibration run.
#pragma once

#include <string>

#include "quadsmc/calibration/survey_calibration.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

/// Markdown report of a survey run: range model, warnings, anchors with
/// sigmas, residual statistics and histograms, outliers, solver summary.
std::string SurveyReport(const io::FlightLog& log, const SurveyOptions& options, const SurveyOutput& out);

}  // namespace quadsmc::calibration
