#pragma once
// Labels on figures (contact sheets, evaluation figures): OpenCV's Hershey font, black.
#include <string>

#include "image.hpp"

namespace nvs::data {

// Draws `text` with its baseline-left at (x, y), about 14 px tall.
void draw_text(Image& image, const std::string& text, int x, int y);

}  // namespace nvs::data
