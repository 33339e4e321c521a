// The statistics figure: three bar charts side by side (trajectory length, actions per episode,
// instruction words), drawn with OpenCV's imgproc and written as PNG through imgcodecs (both
// linked privately by this module only; no OpenCV type reaches a header).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/files.h"
#include "instructions/dataset.h"

namespace fsd::instructions {

namespace {

constexpr int kPanelW = 520, kPanelH = 420;
constexpr int kLeft = 70, kRight = 20, kTop = 50, kBottom = 60;

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, bool centre = false) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
  if (centre) at.x -= sz.width / 2;
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
}

void panel(cv::Mat& img, int x0, const Histogram& h, const std::string& title,
           const std::string& xlabel, cv::Scalar colour) {
  const int plotW = kPanelW - kLeft - kRight, plotH = kPanelH - kTop - kBottom;
  const cv::Point origin(x0 + kLeft, kTop + plotH);
  long long peak = 1;
  for (long long c : h.counts) peak = std::max(peak, c);
  // A round top for the y axis: 1, 2 or 5 times a power of ten.
  const double raw = static_cast<double>(peak) / 4;
  const double p10 = std::pow(10.0, std::floor(std::log10(std::max(1.0, raw))));
  const double step = raw <= p10       ? p10
                      : raw <= 2 * p10 ? 2 * p10
                      : raw <= 5 * p10 ? 5 * p10
                                       : 10 * p10;
  const double top = step * std::ceil(static_cast<double>(peak) / step);
  const std::size_t bins = std::max<std::size_t>(1, h.counts.size());
  const double bw = static_cast<double>(plotW) / static_cast<double>(bins);
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const int bh = static_cast<int>(std::lround(plotH * static_cast<double>(h.counts[i]) / top));
    const int bx0 = origin.x + static_cast<int>(std::lround(bw * static_cast<double>(i))) + 1;
    const int bx1 = origin.x + static_cast<int>(std::lround(bw * static_cast<double>(i + 1))) - 1;
    if (bh > 0)
      cv::rectangle(img, cv::Point(bx0, origin.y - bh), cv::Point(bx1, origin.y), colour,
                    cv::FILLED);
  }
  cv::line(img, origin, cv::Point(origin.x + plotW, origin.y), cv::Scalar(0, 0, 0), 1);
  cv::line(img, origin, cv::Point(origin.x, kTop), cv::Scalar(0, 0, 0), 1);
  char buf[32];
  for (double v = 0; v <= top + 1e-9; v += step) {
    const int y = origin.y - static_cast<int>(std::lround(plotH * v / top));
    cv::line(img, cv::Point(origin.x - 4, y), cv::Point(origin.x, y), cv::Scalar(0, 0, 0), 1);
    std::snprintf(buf, sizeof buf, "%g", v);
    text(img, buf, cv::Point(x0 + 8, y + 4), 0.4);
  }
  const std::size_t label_every = std::max<std::size_t>(1, bins / 10);
  for (std::size_t i = 0; i <= bins; i += label_every) {
    const int x = origin.x + static_cast<int>(std::lround(bw * static_cast<double>(i)));
    cv::line(img, cv::Point(x, origin.y), cv::Point(x, origin.y + 4), cv::Scalar(0, 0, 0), 1);
    std::snprintf(buf, sizeof buf, "%g", h.first_bin + h.bin_width * static_cast<double>(i));
    text(img, buf, cv::Point(x, origin.y + 18), 0.4, true);
  }
  text(img, title, cv::Point(x0 + kPanelW / 2, 30), 0.6, true);
  text(img, xlabel, cv::Point(origin.x + plotW / 2, kPanelH - 15), 0.5, true);
}

}  // namespace

void writeStatisticsPng(const DatasetStatistics& s, const std::string& path) {
  cv::Mat img(kPanelH, 3 * kPanelW, CV_8UC3, cv::Scalar(255, 255, 255));
  // BGR, as imwrite expects.
  panel(img, 0, s.path_length_m, "(a) trajectory length", "length (m)", cv::Scalar(180, 119, 31));
  panel(img, kPanelW, s.action_count, "(b) actions per episode (merged)", "actions",
        cv::Scalar(14, 127, 255));
  panel(img, 2 * kPanelW, s.instruction_words, "(c) instruction length", "words",
        cv::Scalar(44, 160, 44));
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw Error(path + ": cannot encode the PNG");
  writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace fsd::instructions
