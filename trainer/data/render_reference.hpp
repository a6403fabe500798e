#pragma once
// The renderer on the CPU, for tests: the same camera, the same Phong model, and multisampling
// as Vulkan specifies it (the standard 4-sample positions, depth per sample, the fragment shaded
// once per pixel at its centre for each triangle covering a sample, resolve = mean of samples).
// Slow and simple; small scenes only.
#include <span>
#include <vector>

#include "image.hpp"
#include "mesh.hpp"
#include "renderer.hpp"
#include "views.hpp"

namespace nvs::data {

std::vector<Image> render_reference(const Mesh& mesh, std::span<const View> views, const RenderOptions& options);

}  // namespace nvs::data
