// OpenCV's imgproc and imgcodecs are linked privately by core for this file only.
#include "core/chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/files.h"

namespace fsd::chart {

namespace {

constexpr int kLeft = 70, kRight = 20, kTop = 50, kBottom = 60;
const cv::Scalar kInk(30, 30, 30), kAxis(0, 0, 0), kMarkInk(110, 110, 110);

cv::Scalar bgr(Rgb c) {
  return cv::Scalar(c.b, c.g, c.r);
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, bool centre = false) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
  if (centre) at.x -= sz.width / 2;
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kInk, 1, cv::LINE_AA);
}

std::string tickLabel(double v) {
  char buf[32];
  // Ticks are sums of steps: 0.30000000000000004 must read 0.3, and 1e-17 must read 0.
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Maps data values to pixels along one axis; `p0` is where lo goes, `p1` where hi goes.
struct Scale {
  double lo, hi;
  bool log;
  int p0, p1;
  double of(double v) const {
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    const double t = ((log ? std::log10(v) : v) - a) / (b - a);
    return p0 + t * (p1 - p0);
  }
  int px(double v) const { return static_cast<int>(std::lround(of(v))); }
};

std::vector<double> ticksOf(const Axis& a) {
  if (a.log) return logTicks(a.lo, a.hi);
  if (a.tick_step <= 0) return niceTicks(a.lo, a.hi);
  std::vector<double> t;
  for (int i = 0;; ++i) {
    const double v = a.lo + a.tick_step * i;
    if (v > a.hi + 1e-9 * (a.hi - a.lo)) break;
    t.push_back(v);
  }
  return t;
}

void checkAxis(const Axis& a, const char* which, const std::string& path) {
  if (!(std::isfinite(a.lo) && std::isfinite(a.hi) && a.hi > a.lo) || (a.log && a.lo <= 0))
    throw Error(path + ": cannot draw the figure: its " + which + " axis [" + tickLabel(a.lo) +
                ", " + tickLabel(a.hi) + "] is empty" + (a.log ? " or not positive" : ""));
}

void dashedLine(cv::Mat& img, cv::Point from, cv::Point to, cv::Scalar colour) {
  const int n = std::max(1, std::abs(to.y - from.y) / 6);
  for (int i = 0; i < n; i += 2) {
    const cv::Point a = from + (to - from) * i / n, b = from + (to - from) * (i + 1) / n;
    cv::line(img, a, b, colour, 1);
  }
}

void panel(cv::Mat& img, int x0, const Panel& p, const Layout& layout) {
  const int plotW = layout.panel_width - kLeft - kRight;
  const int plotH = layout.panel_height - kTop - kBottom;
  const cv::Point origin(x0 + kLeft, kTop + plotH);
  const Scale sx{p.x.lo, p.x.hi, p.x.log, origin.x, origin.x + plotW};
  const Scale sy{p.y.lo, p.y.hi, p.y.log, origin.y, kTop};
  cv::Mat plot = img(cv::Rect(origin.x, kTop, plotW + 1, plotH + 1));
  const cv::Point shift(-origin.x, -kTop);  // into the plot's own coordinates: lines are clipped

  for (const Bar& b : p.bars) {
    const int bx0 = sx.px(b.x0) + 1, bx1 = sx.px(b.x1) - 1, top = sy.px(std::max(p.y.lo, b.height));
    if (top < origin.y)
      cv::rectangle(plot, cv::Point(bx0, top) + shift, cv::Point(bx1, origin.y) + shift,
                    bgr(p.bar_colour), cv::FILLED);
  }
  for (const Line& l : p.lines) {
    std::vector<cv::Point> pts;
    pts.reserve(l.x.size());
    const std::size_t n = std::min(l.x.size(), l.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (p.y.log && !(l.y[i] > 0)) continue;
      // Sub-pixel coordinates (shift 4) keep a long, dense curve from looking stepped.
      pts.emplace_back(static_cast<int>(std::lround((sx.of(l.x[i]) + shift.x) * 16)),
                       static_cast<int>(std::lround((sy.of(l.y[i]) + shift.y) * 16)));
    }
    if (!pts.empty()) cv::polylines(plot, pts, false, bgr(l.colour), l.thickness, cv::LINE_AA, 4);
  }
  for (const Mark& m : p.marks) {
    const int x = sx.px(m.x);
    dashedLine(img, cv::Point(x, origin.y), cv::Point(x, kTop), kMarkInk);
    text(img, m.label, cv::Point(x + 4, kTop + 14), 0.4);
  }

  cv::line(img, origin, cv::Point(origin.x + plotW, origin.y), kAxis, 1);
  cv::line(img, origin, cv::Point(origin.x, kTop), kAxis, 1);
  for (double v : ticksOf(p.y)) {
    const int y = sy.px(v);
    cv::line(img, cv::Point(origin.x - 4, y), cv::Point(origin.x, y), kAxis, 1);
    text(img, tickLabel(v), cv::Point(x0 + 8, y + 4), 0.4);
  }
  for (double v : ticksOf(p.x)) {
    const int x = sx.px(v);
    cv::line(img, cv::Point(x, origin.y), cv::Point(x, origin.y + 4), kAxis, 1);
    text(img, tickLabel(v), cv::Point(x, origin.y + 18), 0.4, true);
  }
  text(img, p.title, cv::Point(x0 + layout.panel_width / 2, 30), 0.6, true);
  text(img, p.x.label, cv::Point(origin.x + plotW / 2, layout.panel_height - 15), 0.5, true);
  if (!p.y.label.empty()) text(img, p.y.label, cv::Point(x0 + 8, kTop - 8), 0.45);
}

}  // namespace

double niceStep(double raw) {
  const double p10 = std::pow(10.0, std::floor(std::log10(raw)));
  return raw <= p10 ? p10 : raw <= 2 * p10 ? 2 * p10 : raw <= 5 * p10 ? 5 * p10 : 10 * p10;
}

std::vector<double> niceTicks(double lo, double hi, int count) {
  const double step = niceStep((hi - lo) / std::max(1, count - 1));
  std::vector<double> t;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k += 1) {
    // k * step rather than a running sum: no drift, and an exact 0 (not -0, which prints "-0").
    const double v = k * step;
    t.push_back(v == 0 ? 0.0 : v);
  }
  return t;
}

std::vector<double> logTicks(double lo, double hi) {
  std::vector<double> all, decades;
  for (double e = std::floor(std::log10(lo)); e <= std::ceil(std::log10(hi)); e += 1) {
    const double p = std::pow(10.0, e);
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * p;
      if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9)) continue;
      all.push_back(v);
      if (m == 1.0) decades.push_back(v);
    }
  }
  if (all.empty()) return {lo, hi};
  return all.size() > 10 && decades.size() >= 2 ? decades : all;
}

void writePanelsPng(const std::vector<Panel>& panels, const Layout& layout,
                    const std::string& path) {
  for (const Panel& p : panels) {
    checkAxis(p.x, "x", path);
    checkAxis(p.y, "y", path);
  }
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  cv::Mat img(layout.panel_height, n * layout.panel_width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < panels.size(); ++i)
    panel(img, static_cast<int>(i) * layout.panel_width, panels[i], layout);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw Error(path + ": cannot encode the PNG");
  writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace fsd::chart
