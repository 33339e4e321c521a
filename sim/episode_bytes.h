// An episode as exact bytes (core/bytes.h), every field of sim::Episode (world_path too, the
// numbers bit for bit), for episodes that travel between the ranks of one job: a rank that flies
// an episode another generated flies exactly what a single process would. Not a file format
// (episode files are `fsdvln.episode/1`, sim/episode.h).
#pragma once

#include "core/bytes.h"
#include "sim/episode.h"

namespace fsd::sim {

void putEpisode(ByteWriter& out, const Episode& episode);
Episode getEpisode(ByteReader& in);

}  // namespace fsd::sim
