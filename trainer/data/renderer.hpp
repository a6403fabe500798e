#pragma once
// The offscreen Phong renderer on the Vulkan device (engine/raster.hpp; shaders/render_mesh.*):
// a mesh normalised to the unit cube, seen from views of the sphere (views.hpp), PyTorch3D's
// camera and Phong defaults (DESIGN.md section 6), 4x MSAA, RGBA out with alpha = coverage.
// Every view of a mesh is a tile of one target, drawn in one submission.
#include <memory>
#include <span>
#include <vector>

#include "image.hpp"
#include "mesh.hpp"
#include "views.hpp"

namespace nvs {
class Context;
class Raster;
class RasterTexture;
}  // namespace nvs

namespace nvs::data {

struct RenderOptions {
  int size = 128;   // square images, pixels (the paper: 228)
  Camera camera;    // distance and field of view
  int samples = 4;  // MSAA samples asked for (the device's best up to this)
};

// A multisample resolve averages colours with the cleared (transparent black) samples: divide
// by alpha to get straight alpha (what PNG and the augmentation's compositing expect).
void unpremultiply(Image& image);

class Renderer {
 public:
  static constexpr int kMaxViews = 24;
  Renderer(Context& ctx, RenderOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderOptions& options() const { return options_; }
  int samples() const;  // MSAA samples in use

  // One image per view (at most kMaxViews), straight (not premultiplied) alpha. Throws
  // nvs::Error naming `what` for an invalid mesh.
  std::vector<Image> render(const Mesh& mesh, std::span<const View> views, const std::string& what = "mesh");

 private:
  RenderOptions options_;
  std::unique_ptr<Raster> raster_;
  std::shared_ptr<RasterTexture> plain_;
};

}  // namespace nvs::data
