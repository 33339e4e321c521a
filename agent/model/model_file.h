// What the project's model files share (FsdModel's and the baselines' BaselineModel): reading
// their metadata, turning nn's file errors into the project's, and the vocabulary check.
#pragma once

#include <map>
#include <stdexcept>
#include <string>

#include "core/error.h"
#include "instructions/tokenizer.h"

namespace fsd::agent::model {

// "PATH (metadata \"KEY\")": the label of a metadata entry in errors.
std::string metadataLabel(const std::string& path, const std::string& key);
// The entry, or fsd::Error "PATH: __metadata__: expected a \"KEY\" entry, got none".
const std::string& requireMetadata(const std::map<std::string, std::string>& meta,
                                   const std::string& path, const std::string& key);
// The file's "fsdvln" entry must be `schema` ("an agent model file", ... says `what`).
void requireSchema(const std::map<std::string, std::string>& meta, const std::string& path,
                   const char* schema, const std::string& what);

// nn's model-file errors (std::runtime_error) as the project's error, so that a bad model file
// is bad input like any other.
template <class F>
auto modelFileStep(F&& f) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw Error(e.what());
  }
}

// Throws fsd::Error "MODEL_LABEL: vocabulary differs from OTHER_LABEL's: ..." unless `other`
// lists the same tokens in the same order as `mine`.
void checkSameVocabulary(const instructions::Tokenizer& mine, const instructions::Tokenizer& other,
                         const std::string& modelLabel, const std::string& otherLabel);

}  // namespace fsd::agent::model
