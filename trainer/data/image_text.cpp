#include "image_text.hpp"

#include <opencv2/imgproc.hpp>

namespace nvs::data {

void draw_text(Image& image, const std::string& text, int x, int y) {
  cv::Mat m(image.height, image.width, CV_8UC4, image.rgba.data());
  cv::putText(m, text, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0, 255), 1, cv::LINE_AA);
}

}  // namespace nvs::data
