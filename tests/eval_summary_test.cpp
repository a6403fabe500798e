// nvs eval's numbers against hand computations: the selectors on tiny cases with known answers,
// the farthest view's geometry, the bootstrap interval, the summary's JSON, the base sample.
#include <catch2/catch.hpp>
#include <set>

#include "trainer/data/dataset.hpp"
#include "trainer/eval/evaluate.hpp"
#include "trainer/eval/report.hpp"
#include "trainer/eval/sequential.hpp"
#include "trainer/eval/summary.hpp"

using namespace nvs;
using namespace nvs::eval;

namespace {

// A record whose pairs score iou[i] at every threshold.
BaseRecord record(int base, std::vector<float> p, std::vector<double> iou) {
  BaseRecord r;
  r.base = base, r.p = std::move(p);
  for (double v : iou) r.iou.push_back({v, v, v, v});
  return r;
}

}  // namespace

TEST_CASE("The farthest view is the one of smallest cosine between camera directions, ties to the lower index", "[eval]") {
  const auto views = data::view_set(11);
  // View 0 looks from azimuth 0 on the equator; view 5 from azimuth 180 at elevation 30: cos -0.866.
  CHECK(farthest_view(0, views) == 5);
  CHECK(farthest_view(5, views) == 0);
  // The three equator views 60 degrees apart: 0 and 2 are 120 apart; from 1 both are 60 away.
  const auto equator = views.first(3);
  CHECK(farthest_view(0, equator) == 2);
  CHECK(farthest_view(2, equator) == 0);
  CHECK(farthest_view(1, equator) == 0);
  for (int b = 0; b < 11; ++b) {
    const int f = farthest_view(b, views);
    REQUIRE(f != b);
    const glm::vec3 from = data::camera_position(views[size_t(b)], 1);
    for (int i = 0; i < 11; ++i)
      if (i != b) CHECK(glm::dot(from, data::camera_position(views[size_t(f)], 1)) <= glm::dot(from, data::camera_position(views[size_t(i)], 1)) + 1e-6f);
  }
}

TEST_CASE("Each selector picks its view of a known case", "[eval]") {
  const auto views = data::view_set(11).first(3);
  const BaseRecord r = record(1, {0.2f, 0.1f, 0.7f}, {0.5, 0.3, 0.4});
  CHECK(ranking(r.p) == std::vector<int>{2, 0, 1});
  CHECK(method_iou("3d-nvs", r, 1, views) == 0.4);
  CHECK(method_iou("rank-2", r, 1, views) == 0.5);
  CHECK(method_iou("rank-3", r, 1, views) == 0.3);
  CHECK(method_iou("random", r, 1, views) == Approx(0.45));  // the other views, 0 and 2
  CHECK(method_iou("farthest", r, 1, views) == 0.5);         // view 0 (tied with 2)
  CHECK(method_iou("single-view", r, 1, views) == 0.3);
  CHECK(method_iou("oracle", r, 1, views) == 0.5);
  CHECK_THROWS_WITH(method_iou("pix2vox-fixed", r, 1, views), Catch::Contains("no pix2vox-fixed"));
  CHECK_THROWS_WITH(method_iou("rank-4", r, 1, views), Catch::Contains("no rank-4 among 3 views"));
  BaseRecord f = r;
  f.fixed = ByThreshold{0.1, 0.2, 0.3, 0.4};
  CHECK(method_iou("pix2vox-fixed", f, 2, views) == 0.3);
  CHECK(method_names(3, true) == std::vector<std::string>{"3d-nvs", "random", "farthest", "single-view", "oracle", "pix2vox-fixed", "rank-2", "rank-3"});
  // Ties in p go to the lower index, as do ties in IoU for the oracle.
  CHECK(ranking(std::vector<float>{0.25f, 0.5f, 0.25f}) == std::vector<int>{1, 0, 2});
  CHECK(chosen_view("oracle", record(0, {1, 0, 0}, {0.2, 0.6, 0.6}), 0, views) == 1);
}

TEST_CASE("With some views unavailable (Pix3D) every selector chooses among the available ones", "[eval]") {
  const auto views = data::view_set(11).first(4);
  // View 2 is the most probable and the best by IoU, but there is no photograph of it.
  BaseRecord r = record(0, {0.1f, 0.2f, 0.6f, 0.1f}, {0.3, 0.5, 0.9, 0.4});
  r.available = {1, 1, 0, 1};
  CHECK(ranking(r) == std::vector<int>{1, 0, 3});
  CHECK(method_iou("3d-nvs", r, 1, views) == 0.5);
  CHECK(method_iou("rank-3", r, 1, views) == 0.4);
  CHECK_THROWS_WITH(method_iou("rank-4", r, 1, views), Catch::Contains("no rank-4 among 3 views"));
  CHECK(method_iou("random", r, 1, views) == Approx(0.45));  // views 1 and 3
  CHECK(method_iou("oracle", r, 1, views) == 0.5);
  // From view 0 (azimuth 0, the equator) view 2 is 120 degrees away, view 1 60 and view 3 30.
  CHECK(farthest_view(0, views) == 2);
  CHECK(chosen_view("farthest", r, 1, views) == 1);
  // The summary's methods and rank curve stop at the ranks every record has.
  ObjectRecord o{"chair", "a", {r}};
  const nlohmann::ordered_json j = summarize({o}, views, SummaryOptions{});
  CHECK(j["rank_curve"].size() == 3);
  CHECK(!j["methods"].contains("rank-4"));
  CHECK(j["view_choice"]["chair"] == nlohmann::ordered_json{0, 1, 0, 0});
  // The base views of such an object are its available ones.
  data::ObjectEntry e{.category = "chair", .id = "a"};
  e.available = {0, 1, 1, 0};
  CHECK(base_sample(e, 4, 0) == std::vector<int>{1, 2});
  CHECK(base_sample(e, 4, 1) == std::vector<int>{1, 2});
}

TEST_CASE("The bootstrap interval of a mean: hand-computable cases", "[eval]") {
  const std::vector<double> same{0.3, 0.3, 0.3};
  const Interval a = bootstrap_mean(same, std::vector<int>(3, 0), 200, 1);
  CHECK(a.mean == Approx(0.3));
  CHECK(a.lo == Approx(0.3));
  CHECK(a.hi == Approx(0.3));
  // Two values in one stratum: resampled means 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4, so
  // the 2.5% and 97.5% percentiles are 0 and 1.
  const std::vector<double> two{0.0, 1.0};
  const Interval b = bootstrap_mean(two, std::vector<int>{0, 0}, 4000, 2);
  CHECK(b.mean == 0.5);
  CHECK(b.lo == 0.0);
  CHECK(b.hi == 1.0);
  // The same values in two strata of one object each: every resample is the sample itself.
  const Interval c = bootstrap_mean(two, std::vector<int>{0, 1}, 500, 3);
  CHECK(c.lo == 0.5);
  CHECK(c.hi == 0.5);
  // Fixed by the seed.
  const std::vector<double> v{0.1, 0.4, 0.2, 0.9, 0.5};
  const Interval d1 = bootstrap_mean(v, std::vector<int>(5, 0), 300, 7), d2 = bootstrap_mean(v, std::vector<int>(5, 0), 300, 7);
  CHECK(d1.lo == d2.lo);
  CHECK(d1.hi == d2.hi);
  CHECK(d1.lo < d1.mean);
  CHECK(d1.mean < d1.hi);
}

TEST_CASE("The summary: per-object means over bases, category and overall means, rank curve, accuracy, regret, choices", "[eval]") {
  const auto views = data::view_set(11).first(3);
  std::vector<ObjectRecord> records{
      {"chair", "a", {record(0, {0.1f, 0.8f, 0.1f}, {0.2, 0.6, 0.4}), record(2, {0.6f, 0.3f, 0.1f}, {0.3, 0.5, 0.1})}},
      {"chair", "b", {record(1, {0.1f, 0.1f, 0.8f}, {0.1, 0.2, 0.9})}},
      {"table", "c", {record(0, {0.2f, 0.3f, 0.5f}, {0.7, 0.4, 0.3})}},
  };
  SummaryOptions o;
  o.threshold = 2;
  const nlohmann::ordered_json s = summarize(records, views, o);
  CHECK(s["objects"] == 3);
  CHECK(s["bases"] == 4);
  CHECK(s["threshold"].get<double>() == Approx(0.4));
  // 3d-nvs: a: (0.6 + 0.3) / 2 = 0.45; b: 0.9; c: 0.3. Chair 0.675, overall 0.55.
  const auto& nvs = s["methods"]["3d-nvs"];
  CHECK(nvs["categories"]["chair"]["iou"].get<double>() == Approx(0.675));
  CHECK(nvs["categories"]["chair"]["objects"] == 2);
  CHECK(nvs["categories"]["table"]["iou"].get<double>() == Approx(0.3));
  CHECK(nvs["overall"]["iou"].get<double>() == Approx(0.55));
  CHECK(nvs["overall"]["iou_by_threshold"]["0.2"].get<double>() == Approx(0.55));
  // Oracle: a: (0.6 + 0.5) / 2, b: 0.9, c: 0.7.
  CHECK(s["methods"]["oracle"]["overall"]["iou"].get<double>() == Approx((0.55 + 0.9 + 0.7) / 3));
  // The rank curve: rank 1 is 3d-nvs; rank 3, the least probable view: a: (view 2's 0.4 + view
  // 2's 0.1) / 2, b: view 1 (after 0 by index) 0.2, c: view 0 0.7.
  CHECK(s["rank_curve"][0].get<double>() == Approx(0.55));
  CHECK(s["rank_curve"][2].get<double>() == Approx((0.25 + 0.2 + 0.7) / 3));
  // 3d-nvs matches the oracle for a's first base and for b: a 0.5, b 1, c 0.
  CHECK(s["selection_accuracy"].get<double>() == Approx(0.5));
  CHECK(s["regret"].get<double>() == Approx((0.1 + 0.0 + 0.4) / 3));
  CHECK(s["view_choice"]["chair"] == std::vector<int>{1, 1, 1});
  CHECK(s["view_choice"]["table"] == std::vector<int>{0, 0, 1});
  CHECK(s["view_choice_by_base"]["chair"][2] == std::vector<int>{1, 0, 0});
  const auto& ci = nvs["overall"]["ci95"];
  CHECK(ci[0].get<double>() <= 0.55);
  CHECK(ci[1].get<double>() >= 0.55);
  CHECK(best_threshold(records) == 0);  // equal at every threshold: the lowest
  CHECK_THROWS_WITH(summarize({}, views, o), Catch::Contains("the test split has no objects"));

  // The report's claims read the same numbers.
  // Paired, 3d-nvs - random (the mean of the other two views) per object: a: ((0.6 - 0.5) +
  // (0.3 - 0.4)) / 2 = 0, b: 0.9 - 0.5, c: 0.3 - 0.35.
  const auto& d = s["paired_differences"]["3d-nvs - random"];
  CHECK(d["mean"].get<double>() == Approx((0.0 + 0.4 - 0.05) / 3));
  CHECK(d["ci95"][0].get<double>() <= d["mean"].get<double>());
  const std::vector<std::string> c = claims(s);
  REQUIRE(c.size() == 6);
  CHECK(c[4].rfind("holds: the oracle", 0) == 0);
  CHECK(c[5].rfind("holds: the chosen views differ between categories", 0) == 0);
}

TEST_CASE("The interval claim says how many test objects would part intervals that overlap", "[eval]") {
  // 3d-nvs 0.016 above random, each interval 0.03 either side: the widths together (0.06) are
  // 3.75 gaps, so the intervals part at about 56 * 3.75^2 = 787.5 objects.
  nlohmann::ordered_json s = {{"objects", 56}, {"rank_curve", {0.4, 0.3}}, {"view_choice", {{"chair", {1, 0}}, {"table", {0, 1}}}}};
  auto method = [](double iou, double half) { return nlohmann::ordered_json{{"overall", {{"iou", iou}, {"ci95", {iou - half, iou + half}}}}}; };
  s["methods"] = {{"3d-nvs", method(0.351, 0.03)}, {"random", method(0.335, 0.03)}, {"farthest", method(0.33, 0.03)}, {"oracle", method(0.4, 0.03)}};
  s["paired_differences"]["3d-nvs - random"] = {{"mean", 0.016}, {"ci95", {0.01, 0.02}}};
  std::vector<std::string> c = claims(s);
  CHECK(c[0].rfind("does not hold: 3D-NVS above random with non-overlapping 95% intervals", 0) == 0);
  CHECK_THAT(c[0], Catch::Contains("the gap 0.016 is within the half widths together (0.060)") && Catch::Contains("about 788 test objects, not 56"));
  CHECK(c[1].rfind("holds: 3D-NVS above random object by object", 0) == 0);
  // Apart, or not above at all: no estimate.
  s["methods"]["3d-nvs"] = method(0.5, 0.03);
  c = claims(s);
  CHECK(c[0].rfind("holds: 3D-NVS above random", 0) == 0);
  CHECK_THAT(c[0], !Catch::Contains("test objects"));
  s["methods"]["3d-nvs"] = method(0.3, 0.03);
  CHECK_THAT(claims(s)[0], !Catch::Contains("test objects"));
}

TEST_CASE("The base views of an object: all, or a sample fixed by its name", "[eval]") {
  const data::ObjectEntry e{.category = "chair", .id = "x"};
  CHECK(base_sample(e, 11, 0) == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  CHECK(base_sample(e, 11, 11).size() == 11);
  const std::vector<int> s = base_sample(e, 11, 3);
  REQUIRE(s.size() == 3);
  CHECK(std::set<int>(s.begin(), s.end()).size() == 3);
  CHECK(std::is_sorted(s.begin(), s.end()));
  CHECK(base_sample(e, 11, 3) == s);
  for (int b = 0; b < 11; ++b) {
    const int q = fixed_partner("chair", "x", b, 11);
    CHECK(q != b);
    CHECK((q >= 0 && q < 11));
  }
}

TEST_CASE("Sequential selection: each selector's next view and score, and the farthest view from a set", "[eval]") {
  const auto views = data::view_set(11);
  // From one seen view the set rule is the pair rule; from several, the view whose nearest seen
  // view is farthest (largest cosine smallest), ties to the lower index.
  for (int b = 0; b < 11; ++b) CHECK(farthest_view(std::vector<int>{b}, views) == farthest_view(b, views));
  auto nearest = [&](const std::vector<int>& seen, int i) {
    float c = -2;
    for (int s : seen) c = std::max(c, glm::dot(data::camera_position(views[size_t(i)], 1), data::camera_position(views[size_t(s)], 1)));
    return c;
  };
  for (int a = 0; a < 11; ++a)
    for (int b = a + 1; b < 11; ++b) {
      const std::vector<int> seen = {a, b};
      const int f = farthest_view(seen, views);
      REQUIRE(f != a);
      REQUIRE(f != b);
      for (int i = 0; i < 11; ++i)
        if (i != a && i != b) CHECK((nearest(seen, f) < nearest(seen, i) + 1e-6f && (i >= f || nearest(seen, f) < nearest(seen, i) - 1e-6f)));
    }

  const std::vector<float> p = {0.5f, 0.1f, 0.3f, 0.1f};
  const std::vector<double> iou = {0.9, 0.2, 0.4, 0.6};
  const auto four = views.first(4);
  data::SeededRandom draw(7);
  const std::vector<int> base = {0}, two = {0, 2};
  CHECK(next_view("3d-nvs", base, p, iou, four, draw) == 2);
  CHECK(next_view("3d-nvs", two, p, iou, four, draw) == 1);  // 1 and 3 tie
  CHECK(next_view("oracle", base, p, iou, four, draw) == 3);
  CHECK(next_view("oracle", std::vector<int>{0, 3}, p, iou, four, draw) == 2);
  CHECK(next_view("farthest", base, p, iou, four, draw) == farthest_view(0, four));
  std::set<int> drawn;
  for (int k = 0; k < 100; ++k) drawn.insert(next_view("random", two, p, iou, four, draw));
  CHECK(drawn == std::set<int>{1, 3});
  CHECK(step_iou("3d-nvs", base, 2, iou) == 0.4);
  CHECK(step_iou("random", base, 1, iou) == Approx((0.2 + 0.4 + 0.6) / 3));
  CHECK(step_iou("random", two, 3, iou) == Approx(0.4));
  CHECK_THROWS_WITH(next_view("3d-nvs", std::vector<int>{0, 1, 2, 3}, p, iou, four, draw), Catch::Contains("no view left"));
  CHECK_THROWS_WITH(next_view("single-view", base, p, iou, four, draw), Catch::Contains("no sequential selector"));
}

TEST_CASE("The sequential summary: means over objects per number of views, paired differences", "[eval]") {
  // Two objects of two categories; kSequenceMethods order: 3d-nvs, random, farthest, oracle.
  std::vector<SequenceRecord> records = {{"a", "1", {{{0.1, 0.5}, {0.1, 0.3}, {0.1, 0.4}, {0.1, 0.6}}}},
                                         {"b", "2", {{{0.2, 0.4}, {0.2, 0.4}, {0.2, 0.2}, {0.2, 0.5}}}}};
  const nlohmann::ordered_json j = summarize_sequences(records, 0.3, 3);
  CHECK(j["views"] == nlohmann::ordered_json({1, 2}));
  CHECK(j["objects"] == 2);
  CHECK(j["draws"] == 3);
  CHECK(j["methods"]["3d-nvs"]["iou"][0].get<double>() == Approx(0.15));
  CHECK(j["methods"]["3d-nvs"]["iou"][1].get<double>() == Approx(0.45));
  CHECK(j["methods"]["farthest"]["iou"][1].get<double>() == Approx(0.3));
  CHECK(j["methods"]["oracle"]["iou"][1].get<double>() == Approx(0.55));
  // One object a category: every resample within the categories is the data itself.
  const auto& d = j["paired_differences"]["3d-nvs - random"];
  CHECK(d["mean"][0].get<double>() == Approx(0.0));
  CHECK(d["mean"][1].get<double>() == Approx(0.1));
  CHECK(d["ci95"][1][0].get<double>() == Approx(0.1));
  CHECK(d["ci95"][1][1].get<double>() == Approx(0.1));
  CHECK(j["paired_differences"]["3d-nvs - farthest"]["mean"][1].get<double>() == Approx(0.15));
  records[1].iou[2].pop_back();
  CHECK_THROWS_WITH(summarize_sequences(records, 0.3, 3), Catch::Contains("b/2 has a sequence of another length"));
}
