// instructions/: the data the agent learns from. Expert planner over OpenFly's lattice,
// landmark selection, the instruction writer, the tokenizer and the data set builder; uses the
// simulator directly, never agent/. This umbrella header includes the module's public headers.
#pragma once

#include "core/random.h"
#include "instructions/dataset.h"
#include "instructions/episode_builder.h"
#include "instructions/landmarks.h"
#include "instructions/planner.h"
#include "instructions/tokenizer.h"
#include "instructions/writer.h"
