// `fsdvln model info` of a baseline model: the same fsdvln.model_info/1 summary as an agent
// model's (agent/model/model_info.h), its one part named after the policy.
#pragma once

#include <string>

#include "agent/baselines/baseline_model.h"

namespace fsd::agent::baselines {

std::string baselineInfoText(const BaselineModel& model, const std::string& file);
std::string baselineInfoJson(const BaselineModel& model, const std::string& file);

}  // namespace fsd::agent::baselines
