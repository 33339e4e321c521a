// Montages and the choice of their steps, without GL.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "render/montage.h"

using namespace fsd;
using Steps = std::vector<int>;

TEST_CASE("montage steps: the start, the end and where each clause begins", "[render]") {
  // Clauses starting at actions 0, 4 and 9 begin at steps 1, 5 and 10.
  CHECK(render::selectMontageSteps(14, {0, 4, 9}) == Steps{0, 1, 5, 10, 14});
  // A clause starting at the last action shares its step with the end.
  CHECK(render::selectMontageSteps(10, {0, 9}) == Steps{0, 1, 10});
  CHECK(render::selectMontageSteps(0, {0}) == Steps{0});
}

TEST_CASE("montage steps: no more than 8, thinned evenly", "[render]") {
  std::vector<int> clauses;
  for (int a = 0; a < 20; ++a) clauses.push_back(a * 2);  // 20 clauses
  const Steps s = render::selectMontageSteps(40, clauses);
  REQUIRE(s.size() == 8);
  CHECK(s.front() == 0);
  CHECK(s.back() == 40);
  // The six clause steps are spread over the clause steps 1, 3, ..., 39 including both ends.
  CHECK(s[1] == 1);
  CHECK(s[6] == 39);
  CHECK(std::is_sorted(s.begin(), s.end()));
}

TEST_CASE("montage steps: evenly spaced when there are no clauses", "[render]") {
  CHECK(render::selectMontageSteps(7, {}) == Steps{0, 1, 2, 3, 4, 5, 6, 7});
  CHECK(render::selectMontageSteps(3, {}) == Steps{0, 1, 2, 3});
  CHECK(render::selectMontageSteps(70, {}) == Steps{0, 10, 20, 30, 40, 50, 60, 70});
  CHECK(render::selectMontageSteps(70, {}, 3) == Steps{0, 35, 70});
}

TEST_CASE("text wraps at spaces to the width", "[render]") {
  const auto lines =
      render::wrapText("fly forward to the red tower then turn left at the dome", 0.5, 160);
  REQUIRE(lines.size() >= 3);
  std::string joined;
  for (const auto& l : lines) joined += (joined.empty() ? "" : " ") + l;
  CHECK(joined == "fly forward to the red tower then turn left at the dome");
  CHECK(render::wrapText("", 0.5, 100).empty());
}

TEST_CASE("a montage lays frames out in a grid under the title", "[render]") {
  std::vector<cv::Mat> frames;
  std::vector<render::MontageCaption> captions;
  for (int i = 0; i < 6; ++i) {
    frames.emplace_back(112, 112, CV_8UC3, cv::Scalar(40 * i, 200, 255 - 40 * i));
    captions.push_back(
        {i * 3, i == 0 ? "" : "forward_9", i == 2 ? "turn left at the red tower" : ""});
  }
  render::MontageConfig config;
  config.columns = 4;
  config.tile_width = 128;
  config.gap_px = 8;
  const cv::Mat m = render::drawMontage(frames, captions, "Fly to the red tower and stop.", config);
  REQUIRE(m.type() == CV_8UC3);
  CHECK(m.cols == 4 * 128 + 5 * 8);
  // Two rows of tiles: the first frame's colour at the top-left tile, the fifth's below it.
  int top_row_y = -1;
  for (int y = 0; y < m.rows && top_row_y < 0; ++y) {
    if (m.at<cv::Vec3b>(y, 8 + 64) == cv::Vec3b(0, 200, 255)) top_row_y = y;
  }
  REQUIRE(top_row_y > 10);  // below the title
  bool fifth_below = false;
  for (int y = top_row_y + 128; y < m.rows; ++y) {
    fifth_below = fifth_below || m.at<cv::Vec3b>(y, 8 + 64) == cv::Vec3b(160, 200, 95);
  }
  CHECK(fifth_below);
  // Captions are under the tiles: dark text pixels between the tile rows.
  const cv::Mat caption_band = m(cv::Rect(8, top_row_y + 128, 128, 12));
  double lo = 255;
  cv::minMaxLoc(caption_band.reshape(1), &lo);
  CHECK(lo < 100);
}

TEST_CASE("a montage refuses more than 8 frames or missing captions", "[render]") {
  std::vector<cv::Mat> nine(9, cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 0)));
  std::vector<render::MontageCaption> caps(9);
  CHECK_THROWS_AS(render::drawMontage(nine, caps, "x"), Error);
  std::vector<cv::Mat> two(2, cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 0)));
  CHECK_THROWS_AS(render::drawMontage(two, std::vector<render::MontageCaption>(1), "x"), Error);
}
