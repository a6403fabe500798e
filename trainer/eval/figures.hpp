#pragma once
// The figures of the evaluation report (DESIGN.md section 7, the paper's figures 4 to 6), drawn
// with OpenCV onto white: the IoU against the view rank, where 3D-NVS looks from per category,
// and sample rows (base image, the candidate views by p, their reconstructions by rank).
#include <nlohmann/json.hpp>
#include <span>

#include "engine/context.hpp"
#include "trainer/data/image.hpp"
#include "trainer/data/views.hpp"
#include "trainer/eval/evaluate.hpp"

namespace nvs::eval {

// summarize()'s rank_curve, with the random and oracle levels as lines across.
data::Image rank_curve_figure(const nlohmann::ordered_json& summary);
// The sequential selection's IoU against the number of views, a line per selector.
data::Image sequential_figure(const nlohmann::ordered_json& summary);
// One panel per category: the view sphere unrolled (azimuth across, elevation up), a disc at each
// view whose area is how often 3D-NVS chose it (view_choice), the views' indices beside them.
data::Image view_choice_figure(const nlohmann::ordered_json& summary, std::span<const data::View> views);
// Two rows per sample: the base image then the candidate views from the most probable, each
// with its p; under each candidate the reconstruction of the pair (base, it) at `threshold`,
// rendered on the device, with its IoU against the object's voxels.
data::Image sample_rows_figure(Context& ctx, std::span<const Sample> samples, std::span<const data::View> views, float threshold);

}  // namespace nvs::eval
