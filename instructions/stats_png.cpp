// The statistics figure: three bar charts side by side (trajectory length, actions per episode,
// instruction words), described here and drawn by core/chart.h.
#include <algorithm>
#include <cmath>

#include "core/chart.h"
#include "instructions/dataset.h"

namespace fsd::instructions {

namespace {

chart::Panel panel(const Histogram& h, const std::string& title, const std::string& xlabel,
                   chart::Rgb colour) {
  chart::Panel p;
  p.title = title;
  p.bar_colour = colour;
  long long peak = 1;
  for (long long c : h.counts) peak = std::max(peak, c);
  // A round top for the y axis, about four steps above 0.
  const double step = chart::niceStep(std::max(1.0, static_cast<double>(peak) / 4));
  p.y = {0, step * std::ceil(static_cast<double>(peak) / step), false, step, ""};
  const std::size_t bins = std::max<std::size_t>(1, h.counts.size());
  const std::size_t label_every = std::max<std::size_t>(1, bins / 10);
  p.x = {h.first_bin, h.first_bin + h.bin_width * static_cast<double>(bins), false,
         h.bin_width * static_cast<double>(label_every), xlabel};
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double x0 = h.first_bin + h.bin_width * static_cast<double>(i);
    p.bars.push_back({x0, x0 + h.bin_width, static_cast<double>(h.counts[i])});
  }
  return p;
}

}  // namespace

void writeStatisticsPng(const DatasetStatistics& s, const std::string& path) {
  chart::writePanelsPng(
      {panel(s.path_length_m, "(a) trajectory length", "length (m)", {31, 119, 180}),
       panel(s.action_count, "(b) actions per episode (merged)", "actions", {255, 127, 14}),
       panel(s.instruction_words, "(c) instruction length", "words", {44, 160, 44})},
      chart::Layout{}, path);
}

}  // namespace fsd::instructions
