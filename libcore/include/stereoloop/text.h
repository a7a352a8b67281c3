// Small text helpers shared by the parsers of spec strings, options and calibration files.
#pragma once

#include <string>
#include <vector>

namespace stereoloop {

// `s` without leading and trailing white space (std::isspace: blanks, tabs, CR, LF).
std::string Trim(const std::string& s);

// "a, b, c": the items with `separator` between them.
std::string Join(const std::vector<std::string>& items, const std::string& separator = ", ");

// `v` as printf's %g (6 significant digits): numbers in messages, not for reading back.
std::string FormatBrief(double v);

}  // namespace stereoloop
