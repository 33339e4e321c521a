// The world seen from straight above, for people: footprints in their colours, streets, landmark
// labels, a scale bar and a north arrow (north up, east right), with overlays handed in as
// polylines and points: reference path, executed path, start, goal with its success circle,
// collision markers. Pure CPU drawing (OpenCV), no GL context needed.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "worlds/world.h"

namespace fsd::render {

struct MapConfig {
  int size_px = 1024;  // the longer side of the image; the other follows the bounds' aspect
  int margin_px = 24;  // around the world's bounds
  bool labels = true;  // landmark names (or ids) on their footprints
  bool scale_bar = true;
  bool north_arrow = true;
};

// What an episode adds to the map; everything is optional. Positions in world metres (x, y).
struct MapOverlay {
  std::vector<worlds::Vec2> reference_path;  // green, dashed
  std::vector<worlds::Vec2> executed_path;   // blue, solid
  std::optional<worlds::Vec2> start;         // yellow disc
  std::optional<double> start_yaw;           // radians: an arrow from the start
  std::optional<worlds::Vec2> goal;          // red disc with its success circle
  double goal_radius_m = 20;
  std::vector<worlds::Vec2> collisions;  // red crosses
};

class TopDownMap {
 public:
  explicit TopDownMap(const worlds::World& world, const MapConfig& config = {});

  // The map with the overlay on top: CV_8UC3 RGB. The world itself is drawn once, at
  // construction; each call copies it and draws the overlay.
  cv::Mat draw(const MapOverlay& overlay = {}) const;

  // Where a world point lands in the image (pixel units, continuous), and the scale.
  cv::Point2d toPixel(worlds::Vec2 p) const;
  double pixelsPerMetre() const { return ppm_; }
  cv::Size size() const { return base_.size(); }

 private:
  void drawWorld(const worlds::World& world);
  MapConfig config_;
  worlds::Vec2 origin_;  // the world point at the image's top-left corner of the bounds
  double ppm_ = 1;
  cv::Mat base_;
};

// The scale bar's length: 1, 2 or 5 x 10^k metres, the largest not above `max_m`.
double niceLength(double max_m);

}  // namespace fsd::render
