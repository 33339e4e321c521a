// sim/: where the UAV is, what it hits, what it would see as depth, and how well an episode
// went — no GL. Bullet collision world (swept-sphere moves), OctoMap occupancy and ray-cast
// depth, exact clearance from the worlds/ primitives, UAV motion and clock, episodes, metrics.
// This umbrella header includes the module's public headers; none of them includes Bullet,
// OctoMap or a JSON library.
#pragma once

#include "sim/actions.h"
#include "sim/clearance.h"
#include "sim/collision_world.h"
#include "sim/crosscheck.h"
#include "sim/episode.h"
#include "sim/metrics.h"
#include "sim/move_safety.h"
#include "sim/occupancy.h"
#include "sim/simulator.h"
#include "sim/step_record.h"
