// Model files in the safetensors layout (DESIGN.md): 8-byte little-endian header length, a JSON
// header {name: {dtype, shape, data_offsets}} plus `__metadata__` (string -> string; our
// configuration as a JSON string), padded with spaces to 8 bytes, then the tensors' bytes,
// contiguous. Python's safetensors opens what we write and we open what it writes.
//
// Every problem is an fsd::Error with a one-line message "FILE: what is wrong", so that the
// command line reports a bad model file like any other bad input (exit 1).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "agent/nn/param.h"
#include "core/error.h"

namespace fsd::nn {

struct TensorRecord {
  std::string name;
  std::string dtype;                // "F32", "F64", "I64", ... (safetensors names)
  std::vector<std::int64_t> shape;  // row-major
  std::string bytes;                // little-endian data, size = product(shape) * dtype size
};

struct SafetensorsData {
  std::map<std::string, std::string> metadata;
  std::vector<TensorRecord> tensors;  // any order for encoding; file order after decoding
};

// Bytes per element of a safetensors dtype; 0 for an unknown one.
int dtypeSize(const std::string& dtype);

// The file's bytes, laid out as the reference writer does: tensors ordered by dtype (widest
// first, the reference's order) then name, `__metadata__` first with sorted keys, compact
// JSON, header padded with spaces to a multiple of 8.
std::string encodeSafetensors(const SafetensorsData& data);
// Parses and checks a whole file's bytes; `file` names it in errors.
SafetensorsData decodeSafetensors(const std::string& bytes, const std::string& file);

SafetensorsData readSafetensors(const std::string& path);
void writeSafetensors(const std::string& path, const SafetensorsData& data);

// Writes every parameter as F32 under its name, atomically. The metadata gets "format": "pt"
// unless it sets "format"; our configuration goes under a key of the caller's (e.g. "config").
void saveModel(const std::string& path, const ParamList<float>& params,
               const std::map<std::string, std::string>& metadata = {});
// Fills every parameter from the file: names, dtypes and shapes must match exactly, with no
// tensor missing or left over. Returns the metadata. Parameters are untouched on error.
std::map<std::string, std::string> loadModel(const std::string& path,
                                             const ParamList<float>& params);

}  // namespace fsd::nn
