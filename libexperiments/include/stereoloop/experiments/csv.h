// Writing and reading CSV (RFC 4180: comma-separated, fields with commas, quotes or newlines
// quoted).
#pragma once

#include <string>
#include <vector>

namespace stereoloop::experiments {

std::string CsvField(const std::string& text);
// The fields joined by commas, with a trailing "\n".
std::string CsvRow(const std::vector<std::string>& fields);
// Shortest round-trippable-enough text of a number: "%.12g" (integers without a decimal point).
std::string FormatNumber(double value);
// A number for a report line a person reads: "%.6g".
std::string FormatShort(double value);
// The rows of CSV text, each a list of fields (quotes removed, "" inside them as one "); a final
// newline ends the last row rather than starting an empty one; \r\n ends a row too. False (rows
// unspecified) for a quote that is never closed or text after a closing quote.
bool ParseCsv(const std::string& text, std::vector<std::vector<std::string>>* rows);

}  // namespace stereoloop::experiments
