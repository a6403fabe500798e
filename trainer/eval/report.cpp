#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace nvs::eval {

namespace {

using json = nlohmann::ordered_json;

std::string fixed(double v, int digits = 3) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
std::string interval(const json& ci) {
  char b[64];
  std::snprintf(b, sizeof b, "[%.3f, %.3f]", ci[0].get<double>(), ci[1].get<double>());
  return b;
}

// " MEAN [LO, HI] |", a cell of a table (built by appending: GCC 12 warns wrongly about " " + string).
std::string cell(double mean, const json& ci) { return std::string(" ").append(fixed(mean)).append(" ").append(interval(ci)).append(" |"); }

// The table's columns: the selectors (3d-nvs first), then the oracle.
std::vector<std::string> table_methods(const json& s) {
  std::vector<std::string> m;
  for (const char* name : {"3d-nvs", "pix2vox-fixed", "random", "farthest", "single-view", "oracle"})
    if (s["methods"].contains(name)) m.push_back(name);
  return m;
}

// Why a gap can be real and the two intervals still overlap: each interval's width comes from
// how much objects differ from one another, which both selectors share (the paired difference
// removes it). The intervals overlap while the gap is within 3d-nvs's lower half width plus
// random's upper one; those shrink as 1 / sqrt(objects), so at the measured gap the intervals
// part at about objects * (widths / gap)^2 test objects.
std::string objects_to_part(const json& a, const json& r, int64_t objects) {
  const double gap = a["iou"].get<double>() - r["iou"].get<double>();
  const double widths = a["iou"].get<double>() - a["ci95"][0].get<double>() + r["ci95"][1].get<double>() - r["iou"].get<double>();
  const double needed = double(objects) * (widths / gap) * (widths / gap);
  return std::string("; the gap ").append(fixed(gap)).append(" is within the half widths together (").append(fixed(widths)).append(
      "), which come from the spread between objects: at this gap they would part at about ").append(std::to_string(int64_t(std::ceil(needed)))).append(
      " test objects, not ").append(std::to_string(objects));
}

}  // namespace

std::vector<std::string> claims(const json& s) {
  std::vector<std::string> out;
  const json& m = s["methods"];
  auto overall = [&](const char* name) { return m[name]["overall"]; };
  auto verdict = [](bool ok) { return std::string(ok ? "holds: " : "does not hold: "); };
  {
    const json a = overall("3d-nvs"), r = overall("random");
    const bool above = a["iou"].get<double>() > r["iou"].get<double>();
    const bool apart = a["ci95"][0].get<double>() > r["ci95"][1].get<double>();
    out.push_back(verdict(above && apart) + "3D-NVS above random with non-overlapping 95% intervals (3d-nvs " + fixed(a["iou"].get<double>()) + " " +
                  interval(a["ci95"]) + ", random " + fixed(r["iou"].get<double>()) + " " + interval(r["ci95"]) + ")" +
                  (above && !apart ? objects_to_part(a, r, s["objects"].get<int64_t>()) : ""));
    const json& d = s["paired_differences"]["3d-nvs - random"];
    out.push_back(verdict(d["ci95"][0].get<double>() > 0) + "3D-NVS above random object by object: the paired difference's interval above 0 (" +
                  fixed(d["mean"].get<double>()) + " " + interval(d["ci95"]) + ")");
  }
  {
    const json f = overall("farthest"), r = overall("random");
    out.push_back(verdict(r["iou"].get<double>() > f["iou"].get<double>()) + "random above farthest (the paper's order; " +
                  fixed(r["iou"].get<double>()) + " against " + fixed(f["iou"].get<double>()) + ")");
  }
  {
    const std::vector<double> c = s["rank_curve"].get<std::vector<double>>();
    int inversions = 0, head = 0;
    for (size_t k = 1; k < c.size(); ++k)
      if (c[k] > c[k - 1]) ++inversions, head += k < c.size() / 2 ? 1 : 0;
    out.push_back(verdict(c.size() > 1 && c.front() > c.back() && head == 0) + "the rank curve falls: " + std::to_string(inversions) +
                  " of " + std::to_string(c.size() - 1) + " steps rise (" + std::to_string(head) + " in its first half), rank 1 " +
                  fixed(c.front()) + ", rank " + std::to_string(c.size()) + " " + fixed(c.back()));
  }
  {
    const double oracle = overall("oracle")["iou"].get<double>();
    std::string beaten;
    for (const auto& [name, v] : m.items())
      if (name != "oracle" && name != "pix2vox-fixed" && v["overall"]["iou"].get<double>() > oracle) beaten += (beaten.empty() ? "" : ", ") + name;
    out.push_back(verdict(beaten.empty()) + "the oracle (" + fixed(oracle) + ") above every selector of the same model" +
                  (beaten.empty() ? "" : " (not " + beaten + ")"));
  }
  {
    std::set<int> favourites;
    std::string list;
    for (const auto& [category, counts] : s["view_choice"].items()) {
      const std::vector<int64_t> c = counts.get<std::vector<int64_t>>();
      const int top = int(std::max_element(c.begin(), c.end()) - c.begin());
      favourites.insert(top);
      list += (list.empty() ? "" : ", ") + category + " " + std::to_string(top);
    }
    out.push_back(verdict(favourites.size() > 1) + "the chosen views differ between categories (the most chosen view: " + list + ")");
  }
  if (s.contains("sequential")) {
    // Sequential selection: 3D-NVS above each baseline object by object at every N >= 2.
    const json& q = s["sequential"];
    for (const auto& [name, d] : q["paired_differences"].items()) {
      bool all = true;
      std::string figures;
      for (size_t n = 1; n < d["mean"].size(); ++n) {
        all = all && d["ci95"][n][0].get<double>() > 0;
        figures += (figures.empty() ? "" : ", ") + std::to_string(n + 1) + " views " + fixed(d["mean"][n].get<double>()) + " " + interval(d["ci95"][n]);
      }
      out.push_back(verdict(all) + "sequential selection: " + name + " above 0 object by object at every number of views (" + figures + ")");
    }
  }
  return out;
}

std::string report_markdown(const json& s, const ReportInfo& info) {
  std::string md = "# 3D-NVS evaluation\n\n";
  md += "- model: " + info.model + "\n";
  if (!info.pix2vox.empty()) md += "- pix2vox-fixed: " + info.pix2vox + "\n";
  md += "- data: " + info.data + ", split `" + s["split"].get<std::string>() + "`: " + std::to_string(s["objects"].get<int64_t>()) +
        " objects, " + std::to_string(s["bases"].get<int64_t>()) + " (object, base view) cases\n";
  md += "- IoU at threshold " + fixed(s["threshold"].get<double>(), 1) + " (" + info.threshold_source + "); every threshold in the JSON\n";
  md += "- random is the exact mean over the other views; intervals are 95% bootstrap intervals over objects (overall: resampled "
        "within each category, so the mean stays weighted by object count)\n\n";

  md += "## Claims\n\n";
  for (const std::string& c : claims(s)) md += "- " + c + "\n";

  const std::vector<std::string> methods = table_methods(s);
  md += "\n## Two-view IoU by category\n\nThe best selector of each row in bold (the oracle, best by ground truth, bounds them).\n\n";
  md += "| category | objects |";
  for (const std::string& m : methods) md += " " + m + " |";
  md += "\n|---|---:|";
  for (size_t i = 0; i < methods.size(); ++i) md += "---:|";
  md += "\n";
  auto row = [&](const std::string& label, int64_t objects, auto value) {
    double best = -1;
    for (const std::string& m : methods)
      if (m != "oracle") best = std::max(best, value(m));
    md += "| " + label + " | " + std::to_string(objects) + " |";
    for (const std::string& m : methods) {
      const std::string v = fixed(value(m));
      md += " " + (m != "oracle" && value(m) == best ? "**" + v + "**" : v) + " |";
    }
    md += "\n";
  };
  for (const auto& [category, c] : s["methods"]["3d-nvs"]["categories"].items())
    row(category, c["objects"].get<int64_t>(), [&](const std::string& m) { return s["methods"][m]["categories"][category]["iou"].get<double>(); });
  row("**overall**", s["objects"].get<int64_t>(), [&](const std::string& m) { return s["methods"][m]["overall"]["iou"].get<double>(); });
  md += "\nOverall with 95% intervals:";
  for (const std::string& m : methods) md += " " + m + " " + interval(s["methods"][m]["overall"]["ci95"]) + ";";
  md.back() = '.';
  md += "\n\nSelection accuracy (3D-NVS picks a view as good as the oracle's): " + fixed(s["selection_accuracy"].get<double>()) +
        "; regret (oracle IoU minus 3D-NVS's): " + fixed(s["regret"].get<double>()) + ".\n";

  if (s.contains("sequential")) {
    const json& q = s["sequential"];
    md += "\n## Sequential selection\n\nFrom each base view, views taken one at a time, each reconstruction fusing all views taken so "
          "far; NVS-Net reads the mean trunk features of the views seen. Every selector takes a view not seen yet: 3d-nvs the most "
          "probable, farthest the view farthest from its nearest seen view, oracle the best by ground truth (greedy), random "
          "uniformly (" + std::to_string(q["draws"].get<int>()) + " seeded draws; each step scored by the mean over the unseen views). "
          "Mean IoU over " + std::to_string(q["objects"].get<int64_t>()) + " objects with 95% intervals.\n\n| views |";
    for (const auto& [name, m] : q["methods"].items()) md += " " + name + " |";
    for (const auto& [name, d] : q["paired_differences"].items()) md += " " + name + " (paired) |";
    md += "\n|---:|";
    for (size_t i = 0; i < q["methods"].size() + q["paired_differences"].size(); ++i) md += "---:|";
    md += "\n";
    for (size_t n = 0; n < q["views"].size(); ++n) {
      md += std::string("| ").append(std::to_string(n + 1)).append(" |");
      for (const auto& [name, m] : q["methods"].items()) md += cell(m["iou"][n].get<double>(), m["ci95"][n]);
      for (const auto& [name, d] : q["paired_differences"].items()) md += cell(d["mean"][n].get<double>(), d["ci95"][n]);
      md += "\n";
    }
  }

  md += "\n## IoU against the view rank\n\n| rank |";
  const std::vector<double> curve = s["rank_curve"].get<std::vector<double>>();
  for (size_t k = 0; k < curve.size(); ++k) md += std::string(" ").append(std::to_string(k + 1)).append(" |");
  md += "\n|---|";
  for (size_t k = 0; k < curve.size(); ++k) md += "---:|";
  md += "\n| IoU |";
  for (double v : curve) md += std::string(" ").append(fixed(v)).append(" |");
  md += "\n";
  for (const std::string& f : info.figures) md += "\n![" + f + "](" + f + ")\n";
  return md;
}

}  // namespace nvs::eval
