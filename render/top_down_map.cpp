#include "render/top_down_map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"
#include "worlds/footprint.h"
#include "worlds/generator.h"

namespace fsd::render {
namespace {

const cv::Scalar kGround(214, 220, 204);
const cv::Scalar kStreet(150, 150, 156);
const cv::Scalar kText(20, 20, 20);
const cv::Scalar kHalo(255, 255, 255);
const cv::Scalar kReference(40, 160, 60);
const cv::Scalar kExecuted(30, 90, 220);
const cv::Scalar kStart(250, 200, 30);
const cv::Scalar kGoal(220, 40, 40);

cv::Scalar rgbOf(worlds::Rgb c, double s = 1.0) {
  return cv::Scalar(std::min(255.0, c.r * s), std::min(255.0, c.g * s), std::min(255.0, c.b * s));
}

// Sub-pixel coordinates for OpenCV's drawing (shift bits).
constexpr int kShift = 4;
cv::Point fixed(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * (1 << kShift))),
          static_cast<int>(std::lround(p.y * (1 << kShift)))};
}

void haloText(cv::Mat& img, const std::string& text, cv::Point2d centre, double scale) {
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const int thick = std::max(1, static_cast<int>(std::lround(scale * 2)));
  int base = 0;
  const cv::Size sz = cv::getTextSize(text, font, scale, thick, &base);
  const cv::Point org(static_cast<int>(std::lround(centre.x - sz.width / 2.0)),
                      static_cast<int>(std::lround(centre.y + sz.height / 2.0)));
  cv::putText(img, text, org, font, scale, kHalo, thick + 2, cv::LINE_AA);
  cv::putText(img, text, org, font, scale, kText, thick, cv::LINE_AA);
}

}  // namespace

double niceLength(double max_m) {
  if (!(max_m > 0)) return 0;
  const double p = std::pow(10.0, std::floor(std::log10(max_m)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= max_m * (1 + 1e-9)) return m * p;
  return p;
}

TopDownMap::TopDownMap(const worlds::World& world, const MapConfig& config) : config_(config) {
  if (config_.size_px < 64 || config_.size_px > 16384) {
    throw Error("map: size: expected a number of pixels from 64 to 16384, got " +
                std::to_string(config_.size_px));
  }
  const worlds::Bounds& b = world.bounds;
  const double w = std::max(b.max.x - b.min.x, 1.0), h = std::max(b.max.y - b.min.y, 1.0);
  const int margin = std::clamp(config_.margin_px, 0, config_.size_px / 4);
  const double inner = config_.size_px - 2.0 * margin;
  ppm_ = inner / std::max(w, h);
  const int width = static_cast<int>(std::lround(w * ppm_)) + 2 * margin;
  const int height = static_cast<int>(std::lround(h * ppm_)) + 2 * margin;
  // North up: the bounds' max y at the top margin.
  origin_ = {b.min.x - margin / ppm_, b.max.y + margin / ppm_};
  base_ = cv::Mat(height, width, CV_8UC3, cv::Scalar(236, 236, 232));
  drawWorld(world);
}

cv::Point2d TopDownMap::toPixel(worlds::Vec2 p) const {
  return {(p.x - origin_.x) * ppm_, (origin_.y - p.y) * ppm_};
}

void TopDownMap::drawWorld(const worlds::World& world) {
  const worlds::Bounds& b = world.bounds;
  cv::rectangle(base_, fixed(toPixel({b.min.x, b.max.y})), fixed(toPixel({b.max.x, b.min.y})),
                kGround, cv::FILLED, cv::LINE_8, kShift);

  auto fillPart = [&](const worlds::FootprintPart& part, const cv::Scalar& fill,
                      const cv::Scalar& edge) {
    if (part.circle) {
      const int r = static_cast<int>(std::lround(part.radius * ppm_ * (1 << kShift)));
      cv::circle(base_, fixed(toPixel(part.center)), r, fill, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(base_, fixed(toPixel(part.center)), r, edge, 1, cv::LINE_AA, kShift);
      return;
    }
    std::vector<cv::Point> pts;
    for (const worlds::Vec2& v : part.polygon) pts.push_back(fixed(toPixel(v)));
    cv::fillConvexPoly(base_, pts, fill, cv::LINE_AA, kShift);
    cv::polylines(base_, std::vector<std::vector<cv::Point>>{pts}, true, edge, 1, cv::LINE_AA,
                  kShift);
  };
  for (const worlds::Street& s : world.streets) {
    for (const auto& part : worlds::streetFootprint(s).parts) fillPart(part, kStreet, kStreet);
  }
  for (const worlds::Building& bd : world.buildings) {
    for (const auto& part : worlds::footprintOf(bd).parts) {
      fillPart(part, rgbOf(bd.rgb), rgbOf(bd.rgb, 0.55));
    }
  }

  const double text_scale = std::max(0.3, 0.42 * config_.size_px / 1024.0);
  if (config_.labels) {
    for (const worlds::Building& bd : world.buildings) {
      if (!bd.isLandmark()) continue;
      haloText(base_, bd.name.empty() ? bd.id : bd.name, toPixel(bd.center), text_scale);
    }
  }
  const int margin = std::clamp(config_.margin_px, 0, config_.size_px / 4);
  const int pad = std::max(margin, 12);
  if (config_.scale_bar) {
    const double metres = niceLength(0.25 * base_.cols / ppm_);
    const int len = static_cast<int>(std::lround(metres * ppm_));
    const cv::Point a(pad, base_.rows - pad), c(pad + len, base_.rows - pad);
    const int tick = std::max(4, config_.size_px / 160);
    cv::rectangle(base_, a - cv::Point(2, tick + 2), c + cv::Point(2, 2), kHalo, cv::FILLED);
    cv::line(base_, a, c, kText, 2);
    cv::line(base_, a, a - cv::Point(0, tick), kText, 2);
    cv::line(base_, c, c - cv::Point(0, tick), kText, 2);
    const std::string label = std::to_string(static_cast<long long>(std::lround(metres))) + " m";
    haloText(base_, label,
             cv::Point2d(pad + len / 2.0, base_.rows - pad - tick - 10 * text_scale * 2),
             text_scale);
  }
  if (config_.north_arrow) {
    const double s = std::max(10.0, config_.size_px / 40.0);
    const cv::Point2d tip(base_.cols - pad - s, pad + 1.2 * s);
    std::vector<cv::Point> arrow = {fixed(tip), fixed(tip + cv::Point2d(-0.6 * s, 1.6 * s)),
                                    fixed(tip + cv::Point2d(0, 1.2 * s)),
                                    fixed(tip + cv::Point2d(0.6 * s, 1.6 * s))};
    cv::fillPoly(base_, std::vector<std::vector<cv::Point>>{arrow}, kText, cv::LINE_AA, kShift);
    haloText(base_, "N", tip - cv::Point2d(0, 0.6 * s), text_scale * 1.3);
  }
}

cv::Mat TopDownMap::draw(const MapOverlay& o) const {
  cv::Mat img = base_.clone();
  const int line = std::max(2, config_.size_px / 400);
  auto poly = [&](const std::vector<worlds::Vec2>& path) {
    std::vector<cv::Point> pts;
    for (const worlds::Vec2& p : path) pts.push_back(fixed(toPixel(p)));
    return pts;
  };
  if (o.reference_path.size() >= 2) {
    // Dashed: 10-pixel dashes measured along the whole path.
    const double dash = 10.0 * std::max(1.0, config_.size_px / 1024.0);
    double along = 0;
    for (std::size_t i = 1; i < o.reference_path.size(); ++i) {
      const cv::Point2d a = toPixel(o.reference_path[i - 1]), b = toPixel(o.reference_path[i]);
      const double len = cv::norm(b - a);
      for (double t = 0; t < len;) {
        const double phase = std::fmod(along + t, 2 * dash);
        const double step = std::min(len - t, (phase < dash ? dash : 2 * dash) - phase);
        if (phase < dash) {
          cv::line(img, fixed(a + (b - a) * (t / len)), fixed(a + (b - a) * ((t + step) / len)),
                   kReference, line, cv::LINE_AA, kShift);
        }
        t += std::max(step, 1e-6);
      }
      along += len;
    }
  }
  if (o.executed_path.size() >= 2) {
    cv::polylines(img, std::vector<std::vector<cv::Point>>{poly(o.executed_path)}, false, kExecuted,
                  line, cv::LINE_AA, kShift);
  }
  const int dot = std::max(4, config_.size_px / 128);
  if (o.goal) {
    const int r = static_cast<int>(std::lround(o.goal_radius_m * ppm_ * (1 << kShift)));
    cv::circle(img, fixed(toPixel(*o.goal)), r, kGoal, line, cv::LINE_AA, kShift);
    cv::circle(img, fixed(toPixel(*o.goal)), dot << kShift, kGoal, cv::FILLED, cv::LINE_AA, kShift);
  }
  if (o.start) {
    const cv::Point2d s = toPixel(*o.start);
    if (o.start_yaw) {
      const cv::Point2d tip =
          s + 3.0 * dot * cv::Point2d(std::cos(*o.start_yaw), -std::sin(*o.start_yaw));
      cv::arrowedLine(img, fixed(s), fixed(tip), kText, line, cv::LINE_AA, kShift, 0.35);
    }
    cv::circle(img, fixed(s), dot << kShift, kStart, cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(img, fixed(s), dot << kShift, kText, 1, cv::LINE_AA, kShift);
  }
  for (const worlds::Vec2& c : o.collisions) {
    const cv::Point2d p = toPixel(c);
    const double d = 1.2 * dot;
    cv::line(img, fixed(p + cv::Point2d(-d, -d)), fixed(p + cv::Point2d(d, d)), kGoal, line + 1,
             cv::LINE_AA, kShift);
    cv::line(img, fixed(p + cv::Point2d(-d, d)), fixed(p + cv::Point2d(d, -d)), kGoal, line + 1,
             cv::LINE_AA, kShift);
  }
  return img;
}

}  // namespace fsd::render
