// What the project's model files share (FsdModel's and the baselines' BaselineModel): reading
// their metadata, turning nn's file errors into the project's, and the vocabulary check.
#pragma once

#include <map>
#include <stdexcept>
#include <string>

#include "agent/fast/actions.h"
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

// The metadata entries every model file has, written by modelMetadata and read back checked by
// readModelMetadata; the config text is the caller's to parse (its own schema).
struct ModelFileMetadata {
  std::map<std::string, std::string> raw;  // as read: loadModel's must equal it
  std::string config;
  instructions::Tokenizer vocab;
  fast::Normalization normalization;
  std::string provenance;  // a JSON object's text
};
std::map<std::string, std::string> modelMetadata(const char* schema, const std::string& config,
                                                 const fast::Normalization& normalization,
                                                 const instructions::Tokenizer& vocab,
                                                 const std::string& provenance);
// The file's metadata: its schema (requireSchema), config, vocab, normalization and provenance
// entries present and well-formed; one-line fsd::Error naming the file and the entry otherwise.
ModelFileMetadata readModelMetadata(const std::string& path, const char* schema,
                                    const std::string& what);

// Throws fsd::Error "MODEL_LABEL: vocabulary differs from OTHER_LABEL's: ..." unless `other`
// lists the same tokens in the same order as `mine`.
void checkSameVocabulary(const instructions::Tokenizer& mine, const instructions::Tokenizer& other,
                         const std::string& modelLabel, const std::string& otherLabel);

}  // namespace fsd::agent::model
