// Charts for the figures (the data set's histograms, the training loss curves): a row of panels
// with axes, tick labels, bars and lines, drawn with OpenCV and written as one PNG atomically.
// A figure is described, not drawn, by its caller, so that no OpenCV type reaches a header and
// every figure gets the same axes, fonts and margins.
#pragma once

#include <string>
#include <vector>

namespace fsd::chart {

struct Rgb {
  unsigned char r = 0, g = 0, b = 0;
};

struct Axis {
  double lo = 0, hi = 1;  // the range drawn; data outside it is clipped
  // Log axes need lo > 0; their ticks are logTicks(lo, hi).
  bool log = false;
  // 0: about five round ticks (niceTicks); > 0: ticks lo, lo + step, ... (a histogram's bin
  // edges start at its first bin, not at a multiple of the step).
  double tick_step = 0;
  std::string label;  // under the x axis, above the y axis
};

struct Bar {
  double x0 = 0, x1 = 0, height = 0;
};

struct Line {
  std::vector<double> x, y;  // the same length; a point outside a log axis's range is skipped
  Rgb colour;
  int thickness = 1;
};

// A dashed vertical line across the plot with a label at its top (a stage boundary).
struct Mark {
  double x = 0;
  std::string label;
};

struct Panel {
  std::string title;
  Axis x, y;
  std::vector<Bar> bars;  // drawn first, then the lines in order, then the marks
  Rgb bar_colour;
  std::vector<Line> lines;
  std::vector<Mark> marks;
};

struct Layout {
  int panel_width = 520, panel_height = 420;  // pixels; the image is panels x width by height
};

// The smallest of 1, 2 or 5 times a power of ten that is >= raw (> 0).
double niceStep(double raw);
// Multiples of niceStep((hi - lo) / (count - 1)) within [lo, hi].
std::vector<double> niceTicks(double lo, double hi, int count = 5);
// 1, 2 and 5 times the powers of ten within [lo, hi] (lo > 0); only the powers of ten when that
// gives more than 10 ticks; lo and hi themselves when the range holds none.
std::vector<double> logTicks(double lo, double hi);

// Draws the panels left to right on white and writes a PNG: to a temporary name, then renamed.
// Throws fsd::Error naming the file when it cannot be encoded or written, or when an axis is
// empty (hi <= lo, not finite, or log with lo <= 0).
void writePanelsPng(const std::vector<Panel>& panels, const Layout& layout,
                    const std::string& path);

}  // namespace fsd::chart
