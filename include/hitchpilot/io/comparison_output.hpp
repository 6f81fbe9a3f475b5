#pragma once
// Writing a comparison: DIR/comparison.csv (one row per scenario and
// controller) and DIR/comparison.md (the same as Markdown tables).

#include <string>
#include <vector>

#include "hitchpilot/sim/comparison.hpp"

namespace hitchpilot::io {

std::string comparison_csv(const std::vector<ComparisonRow>& rows);
/// `machine` is a line naming where it ran, printed under the tables.
std::string comparison_markdown(const std::vector<ComparisonRow>& rows, const std::string& machine);
/// Writes both files (temporary files, then rename). Throws std::runtime_error naming the path.
void write_comparison(const std::vector<ComparisonRow>& rows, const std::string& machine, const std::string& dir);

}  // namespace hitchpilot::io
