#pragma once
// report.md beside the figures and the JSON of `nvs eval`: the Table-1-style table (categories x
// selectors, the best selector in bold; the oracle is a bound, not a selector), the claims of
// DESIGN.md section 7 checked one by one against the numbers (each says whether it holds), the
// rank curve, the view-choice maps and sample rows.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace nvs::eval {

struct ReportInfo {
  std::string model, pix2vox, data;  // what was evaluated (descriptions for the header)
  std::string threshold_source;      // how the threshold was chosen
  std::vector<std::string> figures;  // file names in the report's directory
};

// The claims the evaluation checks, each a line "holds: ..." or "does not hold: ...".
std::vector<std::string> claims(const nlohmann::ordered_json& summary);

std::string report_markdown(const nlohmann::ordered_json& summary, const ReportInfo& info);

}  // namespace nvs::eval
