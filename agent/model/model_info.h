// An agent model in brief, as `fsdvln model info` shows it: the configuration, parameters per
// part, the normalisation statistics, the vocabulary size and where the model came from.
#pragma once

#include <string>

#include "agent/model/fsd_model.h"

namespace fsd::agent::model {

// Human-readable summary, several lines (the parameters and the statistics as tables), each
// ending in a newline; `file` names the model in the first line.
std::string modelInfoText(const FsdModel& model, const std::string& file);
// `fsdvln.model_info/1` JSON, one object, ending in a newline.
std::string modelInfoJson(const FsdModel& model, const std::string& file);

}  // namespace fsd::agent::model
