#include "figures.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "trainer/data/renderer.hpp"
#include "trainer/data/voxels.hpp"

namespace nvs::eval {

namespace {

// RGBA, the order of data::Image's bytes.
const cv::Scalar kBlack(0, 0, 0, 255), kGrey(160, 160, 160, 255), kBlue(30, 90, 200, 255), kRed(200, 40, 40, 255),
    kGreen(60, 150, 60, 255);

data::Image blank(int w, int h) {
  data::Image im = data::make_image(w, h);
  std::fill(im.rgba.begin(), im.rgba.end(), uint8_t(255));
  return im;
}
cv::Mat mat(data::Image& im) { return cv::Mat(im.height, im.width, CV_8UC4, im.rgba.data()); }
void text(cv::Mat& m, const std::string& s, int x, int y, double scale = 0.45, cv::Scalar c = kBlack) {
  cv::putText(m, s, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}
std::string fixed(double v, int digits = 3) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
data::Image resized(const data::Image& im, int size) {
  data::Image out = data::make_image(size, size);
  cv::Mat src(im.height, im.width, CV_8UC4, const_cast<uint8_t*>(im.rgba.data()));
  cv::Mat dst = mat(out);
  cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
  return out;
}

struct Line {
  std::string label;
  std::vector<double> y;  // at x = 1 .. n; one value: a level drawn across the chart
  cv::Scalar colour;
};

// The lines over x = 1 .. the longest's length, each labelled at its right end.
data::Image line_chart(const std::vector<Line>& lines, const std::string& x_label, const std::string& y_label) {
  constexpr int W = 600, H = 360, L = 60, R = 130, T = 30, Bm = 50;
  data::Image im = blank(W, H);
  cv::Mat m = mat(im);
  size_t n = 1;
  double lo = 1, hi = 0;
  for (const Line& l : lines) {
    n = std::max(n, l.y.size());
    for (double v : l.y) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  const double pad = std::max(0.01, 0.1 * (hi - lo));
  lo = std::max(0.0, lo - pad), hi = std::min(1.0, hi + pad);
  auto px = [&](double k) { return int(L + (W - L - R) * (k - 1) / std::max(1.0, double(n - 1))); };
  auto py = [&](double v) { return int(T + (H - T - Bm) * (hi - v) / std::max(1e-9, hi - lo)); };
  cv::rectangle(m, cv::Point(L, T), cv::Point(W - R, H - Bm), kGrey, 1);
  for (int i = 0; i <= 4; ++i) {
    const double v = lo + (hi - lo) * i / 4;
    text(m, fixed(v), 8, py(v) + 4, 0.4);
  }
  for (size_t k = 1; k <= n; ++k) text(m, std::to_string(k), px(double(k)) - 4, H - Bm + 18, 0.4);
  text(m, x_label, L + 100, H - 12);
  text(m, y_label, 8, 18);
  // Labels at their lines' right ends, moved apart where they would overlap (top to bottom).
  std::vector<std::pair<int, size_t>> at;
  for (size_t i = 0; i < lines.size(); ++i)
    if (!lines[i].y.empty() && !lines[i].label.empty()) at.emplace_back(py(lines[i].y.back()) + 4, i);
  std::sort(at.begin(), at.end());
  for (size_t k = 1; k < at.size(); ++k) at[k].first = std::max(at[k].first, at[k - 1].first + 14);
  for (const auto& [y, i] : at) text(m, lines[i].label + " " + fixed(lines[i].y.back()), W - R + 6, y, 0.4, lines[i].colour);
  for (const Line& l : lines) {
    if (l.y.empty()) continue;
    if (l.y.size() == 1) {
      cv::line(m, cv::Point(L, py(l.y[0])), cv::Point(W - R, py(l.y[0])), l.colour, 1, cv::LINE_AA);
    } else {
      for (size_t k = 0; k < l.y.size(); ++k) {
        const cv::Point p(px(double(k + 1)), py(l.y[k]));
        if (k) cv::line(m, cv::Point(px(double(k)), py(l.y[k - 1])), p, l.colour, 2, cv::LINE_AA);
        cv::circle(m, p, 4, l.colour, cv::FILLED, cv::LINE_AA);
      }
    }
  }
  return im;
}

}  // namespace

data::Image rank_curve_figure(const nlohmann::ordered_json& summary) {
  const double random = summary["methods"]["random"]["overall"]["iou"].get<double>();
  const double oracle = summary["methods"]["oracle"]["overall"]["iou"].get<double>();
  return line_chart({{"", summary.at("rank_curve").get<std::vector<double>>(), kBlue}, {"random", {random}, kRed}, {"oracle", {oracle}, kGreen}},
                    "view rank by p (1: 3D-NVS's choice)", "mean IoU at " + fixed(summary["threshold"].get<double>(), 1));
}

data::Image sequential_figure(const nlohmann::ordered_json& summary) {
  const nlohmann::ordered_json& s = summary.at("sequential");
  std::vector<Line> lines;
  const cv::Scalar colours[] = {kBlue, kRed, kGrey, kGreen};
  size_t k = 0;
  for (const auto& [method, m] : s["methods"].items()) lines.push_back({method, m["iou"].get<std::vector<double>>(), colours[k++ % 4]});
  return line_chart(lines, "views taken (1: the base alone)", "mean IoU at " + fixed(s["threshold"].get<double>(), 1));
}

data::Image view_choice_figure(const nlohmann::ordered_json& summary, std::span<const data::View> views) {
  const auto& choice = summary.at("view_choice");
  constexpr int PW = 260, PH = 150, M = 24, Cols = 4;
  const int n = int(choice.size()), rows = std::max(1, (n + Cols - 1) / Cols);
  data::Image im = blank(Cols * PW, rows * PH);
  cv::Mat m = mat(im);
  int panel = 0;
  for (const auto& [category, counts_json] : choice.items()) {
    const std::vector<int64_t> counts = counts_json.get<std::vector<int64_t>>();
    int64_t total = 0;
    for (int64_t c : counts) total += c;
    const int x0 = (panel % Cols) * PW, y0 = (panel / Cols) * PH;
    ++panel;
    auto px = [&](double az) { return int(x0 + M + (PW - 2 * M) * std::fmod(az + 360.0, 360.0) / 360.0); };
    auto py = [&](double el) { return int(y0 + 22 + (PH - 40) * (90.0 - el) / 180.0); };
    cv::rectangle(m, cv::Point(x0 + M, py(90)), cv::Point(x0 + PW - M, py(-90)), kGrey, 1);
    cv::line(m, cv::Point(x0 + M, py(0)), cv::Point(x0 + PW - M, py(0)), kGrey, 1);
    text(m, category + " (" + std::to_string(total) + ")", x0 + M, y0 + 16);
    for (size_t v = 0; v < views.size() && v < counts.size(); ++v) {
      const cv::Point c(px(views[v].azimuth), py(views[v].elevation));
      cv::circle(m, c, 2, kGrey, cv::FILLED);
      if (counts[v] > 0 && total > 0)
        cv::circle(m, c, std::max(2, int(std::lround(18.0 * std::sqrt(double(counts[v]) / double(total))))), kBlue, cv::FILLED, cv::LINE_AA);
      text(m, std::to_string(v), c.x + 4, c.y - 3, 0.3);
    }
  }
  return im;
}

data::Image sample_rows_figure(Context& ctx, std::span<const Sample> samples, std::span<const data::View> views, float threshold) {
  constexpr int kTile = 96, kLabel = 16;
  const int V = int(views.size());
  data::Image im = blank((V + 1) * kTile, std::max<int>(1, int(samples.size())) * 2 * (kTile + kLabel));
  cv::Mat m = mat(im);
  data::RenderOptions ro;
  ro.size = kTile;
  data::Renderer renderer(ctx, ro);
  const std::array<data::View, 1> look{{{45, 30}}};
  size_t t = 0;
  while (t + 1 < kThresholds.size() && kThresholds[t] < threshold - 1e-6f) ++t;
  for (size_t s = 0; s < samples.size(); ++s) {
    const Sample& smp = samples[s];
    const int y0 = int(s) * 2 * (kTile + kLabel);
    data::paste_on_white(im, resized(data::read_image(smp.object->images[size_t(smp.record.base)]), kTile), 0, y0 + kLabel);
    text(m, smp.object->category + " base " + std::to_string(smp.record.base), 2, y0 + 12, 0.35);
    const std::vector<int> order = ranking(smp.record);  // the available views only (Pix3D)
    for (int r = 0; r < int(order.size()); ++r) {
      const int v = order[size_t(r)], x = (r + 1) * kTile;
      data::paste_on_white(im, resized(data::read_image(smp.object->images[size_t(v)]), kTile), x, y0 + kLabel);
      char label[48];
      std::snprintf(label, sizeof label, "#%d v%d p %.2f", r + 1, v, double(smp.record.p[size_t(v)]));
      text(m, label, x + 2, y0 + 12, 0.32);
      data::VoxelGrid grid = data::VoxelGrid::empty(smp.voxel_dim);
      for (size_t i = 0; i < grid.occupied.size(); ++i) grid.occupied[i] = smp.volumes[size_t(v)][i] >= threshold ? 1 : 0;
      const int yr = y0 + kTile + kLabel;
      if (grid.count() > 0) data::paste_on_white(im, renderer.render(data::voxel_mesh(grid), look, "a reconstruction").front(), x, yr + kLabel);
      text(m, "IoU " + fixed(smp.record.iou[size_t(v)][t]), x + 2, yr + 12, 0.35);
    }
  }
  return im;
}

}  // namespace nvs::eval
