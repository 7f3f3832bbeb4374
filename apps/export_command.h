// `quadsmc export`: verified gains -> C headers for the flight firmware (docs/export.md).
#pragma once

#include <iosfwd>

#include "apps/command.h"
#include "quadsmc/firmware/exporter.h"

namespace quadsmc::apps {

/// Runs the export; prints the verification table to `out`. Throws
/// io::InputError on bad input and firmware::ExportRefused when verification
/// fails without --force; nothing is written then. Returns kExitSuccess, or
/// kExitCheckFailed when --force wrote an export that failed verification.
int RunExport(const firmware::ExportOptions& options, std::ostream& out);

/// Adds `export` to the program's parser.
Command AddExportCommand(CLI::App& app);

}  // namespace quadsmc::apps
