#include "render/montage.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "core/error.h"

namespace fsd::render {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

int thicknessOf(double scale) {
  return std::max(1, static_cast<int>(std::lround(scale * 2)));
}

int textWidth(const std::string& s, double scale) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thicknessOf(scale), &base).width;
}

int lineHeight(double scale) {
  int base = 0;
  const cv::Size sz = cv::getTextSize("Ag", kFont, scale, thicknessOf(scale), &base);
  return sz.height + base + static_cast<int>(std::lround(6 * scale));
}

// k indices spread evenly over [0, n - 1], both ends included.
std::vector<std::size_t> evenly(std::size_t n, std::size_t k) {
  std::vector<std::size_t> out;
  if (n == 0 || k == 0) return out;
  if (k == 1) return {0};
  for (std::size_t i = 0; i < k; ++i) {
    out.push_back(
        static_cast<std::size_t>(std::llround(double(i) * double(n - 1) / double(k - 1))));
  }
  return out;
}

}  // namespace

std::vector<int> selectMontageSteps(int last_step, const std::vector<int>& clause_first_actions,
                                    int max_frames) {
  max_frames = std::max(2, max_frames);
  last_step = std::max(0, last_step);
  if (last_step == 0) return {0};
  std::set<int> chosen = {0, last_step};
  std::set<int> clause_steps;
  for (int a : clause_first_actions) {
    const int s = std::clamp(a + 1, 0, last_step);
    if (s != 0 && s != last_step) clause_steps.insert(s);
  }
  if (!clause_first_actions.empty()) {
    const std::vector<int> inner(clause_steps.begin(), clause_steps.end());
    for (std::size_t i :
         evenly(inner.size(), std::min<std::size_t>(inner.size(), max_frames - 2))) {
      chosen.insert(inner[i]);
    }
  } else {
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(last_step) + 1,
                                         static_cast<std::size_t>(max_frames));
    for (std::size_t i : evenly(static_cast<std::size_t>(last_step) + 1, k)) {
      chosen.insert(static_cast<int>(i));
    }
  }
  return {chosen.begin(), chosen.end()};
}

std::vector<std::string> wrapText(const std::string& text, double font_scale, int max_width_px,
                                  int max_lines) {
  static const std::string kEllipsis = "...";
  max_lines = std::max(1, max_lines);
  const auto fits = [&](const std::string& s) { return textWidth(s, font_scale) <= max_width_px; };
  // The longest start of `s` that fits with the ellipsis after it (at least one character, so
  // that a narrow line still shows something).
  const auto cut = [&](const std::string& s) {
    std::size_t n = 1;
    while (n < s.size() && fits(s.substr(0, n + 1) + kEllipsis)) ++n;
    return s.substr(0, n) + kEllipsis;
  };
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string word, line;
  bool more = false;  // text left over once max_lines are full
  while (words >> word) {
    if (!fits(word)) word = cut(word);
    const std::string candidate = line.empty() ? word : line + " " + word;
    if (!line.empty() && !fits(candidate)) {
      lines.push_back(line);
      line = word;
      if (static_cast<int>(lines.size()) == max_lines) {
        more = true;
        break;
      }
    } else {
      line = candidate;
    }
  }
  if (more) {
    std::string& last = lines.back();
    if (last.size() > kEllipsis.size() &&
        last.compare(last.size() - kEllipsis.size(), kEllipsis.size(), kEllipsis) == 0) {
      last.resize(last.size() - kEllipsis.size());  // a word cut already: one ellipsis is enough
    }
    // Words go from the end until the ellipsis fits; a single word is cut instead.
    while (!fits(last + kEllipsis) && last.find(' ') != std::string::npos) {
      last.erase(last.rfind(' '));
    }
    last = fits(last + kEllipsis) ? last + kEllipsis : cut(last);
  } else if (!line.empty()) {
    lines.push_back(line);
  }
  return lines;
}

cv::Mat drawMontage(const std::vector<cv::Mat>& frames, const std::vector<MontageCaption>& captions,
                    const std::string& instruction, const MontageConfig& config) {
  if (frames.empty() || frames.size() > static_cast<std::size_t>(kMontageMaxFrames)) {
    throw Error("montage: expected 1 to 8 frames, got " + std::to_string(frames.size()));
  }
  if (captions.size() != frames.size()) {
    throw Error("montage: expected one caption per frame (" + std::to_string(frames.size()) +
                "), got " + std::to_string(captions.size()));
  }
  for (const cv::Mat& f : frames) {
    if (f.empty() || f.type() != CV_8UC3) throw Error("montage: expected non-empty RGB frames");
  }
  const int n = static_cast<int>(frames.size());
  const int cols = std::clamp(config.columns, 1, n);
  const int rows = (n + cols - 1) / cols;
  const int tw = std::max(32, config.tile_width);
  int th = 0;
  for (const cv::Mat& f : frames)
    th = std::max(th, static_cast<int>(std::lround(double(tw) * f.rows / f.cols)));
  const int gap = std::max(0, config.gap_px);
  const double small = config.font_scale, big = config.font_scale * 1.25;
  const int width = cols * tw + (cols + 1) * gap;

  const std::vector<std::string> title =
      wrapText(instruction, big, width - 2 * gap, kMontageTitleLines);
  const int title_h = static_cast<int>(title.size()) * lineHeight(big) + (title.empty() ? 0 : gap);
  std::vector<std::vector<std::string>> caption_lines;
  int caption_rows = 1;
  for (const MontageCaption& c : captions) {
    std::vector<std::string> lines = {"step " + std::to_string(c.step) + ": " +
                                      (c.action.empty() ? std::string("start") : c.action)};
    for (const std::string& l : wrapText(c.note, small, tw, kMontageNoteLines)) lines.push_back(l);
    caption_rows = std::max(caption_rows, static_cast<int>(lines.size()));
    caption_lines.push_back(std::move(lines));
  }
  const int caption_h = caption_rows * lineHeight(small) + gap / 2;
  const int cell_h = th + caption_h;
  const int height = gap + title_h + rows * cell_h + rows * gap;
  cv::Mat out(height, width, CV_8UC3, cv::Scalar(255, 255, 255));

  int y = gap;
  for (const std::string& line : title) {
    y += lineHeight(big);
    cv::putText(out, line, cv::Point(gap, y - lineHeight(big) / 4), kFont, big, cv::Scalar(0, 0, 0),
                thicknessOf(big), cv::LINE_AA);
  }
  const int grid_top = gap + title_h;
  for (int i = 0; i < n; ++i) {
    const int x0 = gap + (i % cols) * (tw + gap);
    const int y0 = grid_top + (i / cols) * (cell_h + gap);
    cv::Mat tile;
    const int h = static_cast<int>(std::lround(double(tw) * frames[i].rows / frames[i].cols));
    cv::resize(frames[i], tile, cv::Size(tw, h), 0, 0,
               tw < frames[i].cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    tile.copyTo(out(cv::Rect(x0, y0, tw, h)));
    int ly = y0 + th;
    for (std::size_t l = 0; l < caption_lines[static_cast<std::size_t>(i)].size(); ++l) {
      ly += lineHeight(small);
      const cv::Scalar colour = l == 0 ? cv::Scalar(0, 0, 0) : cv::Scalar(70, 70, 70);
      cv::putText(out, caption_lines[static_cast<std::size_t>(i)][l],
                  cv::Point(x0, ly - lineHeight(small) / 4), kFont, small, colour,
                  thicknessOf(small), cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace fsd::render
