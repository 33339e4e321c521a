// The pictures of a run dump and of an episode, drawn with render/'s map and montage: the
// top-down map with the reference and executed paths, start, goal and collisions, and the
// montage of the paper's Figure 4 layout.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "sim/episode.h"
#include "sim/step_record.h"
#include "worlds/world.h"

namespace fsd::agent {

cv::Mat drawRunTopdown(const worlds::World& world, const sim::ResolvedEpisode& episode,
                       const std::vector<sim::StepRecord>& steps);
// One tile per clause of the episode; `frames[i]` is the frame of step i (empty where none was
// taken).
cv::Mat drawRunMontage(const sim::Episode& episode, const std::vector<sim::StepRecord>& steps,
                       const std::vector<cv::Mat>& frames);
// An episode's map: its reference path, start and goal (`fsdvln world map --episode`).
cv::Mat drawEpisodeMap(const worlds::World& world, const sim::Episode& episode, int size_px = 1024);

}  // namespace fsd::agent
