// Montages for people, in the layout of the paper's Figure 4: at most 8 frames of an episode
// in a grid, the instruction as the title, a caption under each frame (step, action, note).
// Which steps to show is its own function: step 0, the last step, and the first step of each
// instruction clause (evenly spaced steps when there are no clauses). Pure CPU (OpenCV).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace fsd::render {

inline constexpr int kMontageMaxFrames = 8;
// Lines of text a montage shows at most, whatever the input, so that its size stays bounded: the
// title (the instruction) and each caption's note. Generated instructions wrap to at most 7
// lines and clauses to 9 (the 300-episode build); longer text ends in "...".
inline constexpr int kMontageTitleLines = 12;
inline constexpr int kMontageNoteLines = 12;
// wrapText's default bound.
inline constexpr int kMaxWrappedLines = 64;

// The steps to show for an episode whose step records run from 0 to `last_step`. A clause whose
// first action has index a (0-based into the actions) begins at step a + 1, the step record of
// that action (the frame taken after it). Always step 0 and `last_step`; then the clause steps
// in between, thinned evenly when more than max_frames - 2; with no clauses, max_frames steps
// spread evenly. Sorted, no repeats, at most max_frames (>= 2).
std::vector<int> selectMontageSteps(int last_step, const std::vector<int>& clause_first_actions,
                                    int max_frames = kMontageMaxFrames);

struct MontageCaption {
  int step = 0;
  std::string action;  // empty for step 0: shown as "start"
  std::string note;    // optional: the clause, a collision, ...
};

struct MontageConfig {
  int columns = 4;
  int tile_width = 256;  // frames are scaled to this width, keeping their aspect
  int gap_px = 8;
  double font_scale = 0.5;
};

// frames: CV_8UC3 RGB, 1 to 8 of them, one caption each. Returns CV_8UC3 RGB on white.
// Throws fsd::Error on more than 8 frames, a caption count that differs, or an empty frame.
cv::Mat drawMontage(const std::vector<cv::Mat>& frames, const std::vector<MontageCaption>& captions,
                    const std::string& instruction, const MontageConfig& config = {});

// Splits `text` at spaces into lines no wider than `max_width_px` in OpenCV's simplex font at
// `font_scale`: a word longer than a line gets a line of its own, cut to the width with "...";
// text that needs more than `max_lines` lines is cut after the last one, which ends in "...".
std::vector<std::string> wrapText(const std::string& text, double font_scale, int max_width_px,
                                  int max_lines = kMaxWrappedLines);

}  // namespace fsd::render
