// sim/: where the UAV is, what it hits, what it would see as depth, and how well an episode
// went — no GL. Bullet collision world (swept-sphere moves), OctoMap occupancy and ray-cast
// depth, exact clearance from the worlds/ primitives, UAV motion and clock, episodes, metrics.
// (Headers arrive with the simulator-core issue.)
#pragma once
