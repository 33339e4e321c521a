// Writing images for people and programs: PNGs from the project's RGB frames (converted to
// OpenCV's BGR only here), written atomically; depth images as a colour map for people or as
// 16-bit millimetres for programs (the run dump's depth/ and depth_mm/, DESIGN.md).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace fsd::render {

// Writes a CV_8UC3 RGB, CV_8UC1 or CV_16UC1 image as PNG: to a temporary name, then renamed.
// Throws fsd::Error naming the file when it cannot be written.
void writePng(const std::string& path, const cv::Mat& image);

// Depth in metres (CV_32F) -> CV_8UC3 RGB: near is warm and bright, far is dark blue,
// max_range and beyond black.
cv::Mat colorizeDepth(const cv::Mat& depth_m, double max_range);
// Depth in metres -> CV_16UC1 millimetres, rounded, clamped to 65535 (65.535 m: farther depths,
// max_range 100 m among them, read 65535).
cv::Mat depthToMillimetres(const cv::Mat& depth_m);

}  // namespace fsd::render
