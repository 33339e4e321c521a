#include "render/image_io.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace fsd::render {

void writePng(const std::string& path, const cv::Mat& image) {
  cv::Mat out;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
  } else if (image.type() == CV_8UC1 || image.type() == CV_16UC1) {
    out = image;
  } else {
    throw Error(path + ": cannot write: expected an 8-bit RGB, 8-bit grey or 16-bit grey image");
  }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", out, bytes)) throw Error(path + ": cannot write: PNG encoding failed");
  writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

cv::Mat colorizeDepth(const cv::Mat& depth_m, double max_range) {
  CV_Assert(depth_m.type() == CV_32F);
  cv::Mat grey(depth_m.size(), CV_8UC1);
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* in = depth_m.ptr<float>(r);
    unsigned char* out = grey.ptr<unsigned char>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      const double t = std::clamp(in[c] / max_range, 0.0, 1.0);
      // sqrt spreads the near range, where a UAV needs to tell metres apart.
      out[c] = static_cast<unsigned char>(std::lround(255 * (1 - std::sqrt(t))));
    }
  }
  cv::Mat bgr;
  cv::applyColorMap(grey, bgr, cv::COLORMAP_TURBO);
  // applyColorMap gives BGR; the project's images are RGB. Nothing (max_range) stays black.
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  rgb.setTo(cv::Scalar(0, 0, 0), grey == 0);
  return rgb;
}

cv::Mat depthToMillimetres(const cv::Mat& depth_m) {
  CV_Assert(depth_m.type() == CV_32F);
  cv::Mat mm(depth_m.size(), CV_16UC1);
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* in = depth_m.ptr<float>(r);
    std::uint16_t* out = mm.ptr<std::uint16_t>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      out[c] = static_cast<std::uint16_t>(std::clamp(std::lround(in[c] * 1000.0), 0L, 65535L));
    }
  }
  return mm;
}

}  // namespace fsd::render
