// Model files: the published safetensors layout, byte for byte, and one-line errors.
#include <catch2/catch.hpp>
#include <fstream>

#include "agent/nn/nn.h"
#include "core/files.h"
#include "support/support.h"

using namespace fsd::nn;

namespace {

// Written by hand from the safetensors format description: u64 little-endian header size
// (152 = 149 bytes of JSON + 3 spaces of padding), the JSON header, then the data:
// bias = [1, -2] and weight = [[0.5, 0.25], [-1, 3]] as little-endian float32.
const std::string kFixture =
    std::string("\x98\x00\x00\x00\x00\x00\x00\x00", 8) +
    "{\"__metadata__\":{\"format\":\"pt\"},"
    "\"bias\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8]},"
    "\"weight\":{\"dtype\":\"F32\",\"shape\":[2,2],\"data_offsets\":[8,24]}}   " +
    std::string("\x00\x00\x80\x3f\x00\x00\x00\xc0", 8) +
    std::string("\x00\x00\x00\x3f\x00\x00\x80\x3e\x00\x00\x80\xbf\x00\x00\x40\x40", 16);

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string errorOf(const std::string& bytes) {
  try {
    decodeSafetensors(bytes, "model.safetensors");
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("A hand-written safetensors file loads, and our writer reproduces its bytes",
          "[nn][safetensors]") {
  REQUIRE(kFixture.size() == 8 + 152 + 24);
  const fsd::test::TempDir dir("nn-fixture");
  const std::string path = dir / "fixture.safetensors";
  writeBytes(path, kFixture);
  Linear<float> lin(2, 2);
  ParamList<float> params;
  lin.addParams("", params);
  const auto metadata = loadModel(path, params);
  REQUIRE(metadata.at("format") == "pt");
  REQUIRE(lin.bias.value(0, 0) == 1.0f);
  REQUIRE(lin.bias.value(1, 0) == -2.0f);
  REQUIRE(lin.weight.value(0, 0) == 0.5f);
  REQUIRE(lin.weight.value(0, 1) == 0.25f);  // row-major [out, in]
  REQUIRE(lin.weight.value(1, 0) == -1.0f);
  REQUIRE(lin.weight.value(1, 1) == 3.0f);
  const std::string out = dir / "rewritten.safetensors";
  saveModel(out, params);  // "format": "pt" is added by default
  REQUIRE(fsd::readTextFile(out) == kFixture);
}

TEST_CASE("Metadata strings with quotes and control characters survive a round trip",
          "[nn][safetensors]") {
  SafetensorsData d;
  d.metadata["fsdvln.config"] = "{\"dim\": 256, \"name\": \"a\\\\b\"}\n\t\x01 caf\xc3\xa9";
  d.tensors.push_back({"x", "I64", {1}, std::string(8, '\x07')});
  const std::string bytes = encodeSafetensors(d);
  REQUIRE((bytes.size() - 8) % 8 == 0);
  const SafetensorsData back = decodeSafetensors(bytes, "m");
  REQUIRE(back.metadata == d.metadata);
  REQUIRE(back.tensors.size() == 1);
  REQUIRE(back.tensors[0].bytes == d.tensors[0].bytes);
  REQUIRE(encodeSafetensors(back) == bytes);
}

TEST_CASE("Truncated, corrupt and mismatched files fail with one line naming the file",
          "[nn][safetensors]") {
  CHECK_THAT(errorOf(kFixture.substr(0, 5)), Catch::StartsWith("model.safetensors: truncated"));
  CHECK_THAT(errorOf(kFixture.substr(0, 100)), Catch::StartsWith("model.safetensors: truncated"));
  CHECK_THAT(errorOf(kFixture.substr(0, kFixture.size() - 4)), Catch::Contains("truncated"));
  CHECK_THAT(errorOf(kFixture + "xxxx"), Catch::Contains("corrupt: the tensors cover 24 bytes"));
  std::string badJson = kFixture;
  badJson[8 + 15] = '#';  // the colon after "__metadata__"
  CHECK_THAT(errorOf(badJson), Catch::StartsWith("model.safetensors: corrupt header at byte"));
  std::string badShape = kFixture;
  badShape.replace(badShape.find("[2,2]"), 5, "[2,3]");
  CHECK_THAT(errorOf(badShape),
             Catch::Contains("tensor \"weight\": data_offsets [8, 24] do not hold shape [2, 3]"));
  std::string badType = kFixture;
  badType.replace(badType.find("F32"), 3, "F33");
  CHECK_THAT(errorOf(badType), Catch::Contains("unknown dtype \"F33\""));
  for (const std::string& e :
       {errorOf(kFixture.substr(0, 100)), errorOf(badJson), errorOf(badShape)})
    CHECK(e.find('\n') == std::string::npos);

  const fsd::test::TempDir dir("nn-mismatch");
  const std::string path = dir / "mismatch.safetensors";
  writeBytes(path, kFixture);
  auto loadError = [&](Linear<float>& lin, const std::string& prefix) {
    ParamList<float> params;
    lin.addParams(prefix, params);
    try {
      loadModel(path, params);
    } catch (const fsd::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Linear<float> wide(3, 2), noBias(2, 2, false), renamed(2, 2);
  CHECK(loadError(wide, "") ==
        path + ": tensor \"weight\" has shape [2, 2], the model expects [2, 3]");
  CHECK(loadError(noBias, "") == path + ": unexpected tensor \"bias\" (not in the model)");
  CHECK(loadError(renamed, "fc") == path + ": missing tensor \"fc.weight\"");
  CHECK(wide.weight.value.isZero());  // untouched on error
  try {
    readSafetensors(dir / "does-not-exist");
    FAIL("no error");
  } catch (const fsd::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("cannot open"));
  }
}

TEST_CASE("Save then load gives a model with identical outputs", "[nn][safetensors]") {
  DiT<float>::Config c;
  c.dim = 32;
  c.heads = 4;
  c.blocks = 2;
  c.mlpHidden = 64;
  c.contextDim = 24;
  c.freqDim = 16;
  c.outDim = 3;
  DiT<float> a(c), b(c);
  Rng rng(5), other(6);
  a.init(rng, false);
  b.init(other, false);
  const fsd::test::TempDir dir("nn-dit");
  const std::string path = dir / "dit.safetensors";
  saveModel(path, a.params(), {{"fsdvln.config", "{\"dim\":32}"}});
  const auto meta = loadModel(path, b.params());
  REQUIRE(meta.at("fsdvln.config") == "{\"dim\":32}");
  const Layout lx = Layout::uniform(1, 4), lc = Layout::uniform(1, 7);
  const Mat<float> x = Mat<float>::Random(32, 4), ctx = Mat<float>::Random(24, 7);
  REQUIRE(a.forward(x, lx, {2.0f}, ctx, lc) == b.forward(x, lx, {2.0f}, ctx, lc));
  // The header lists every parameter under its PyTorch name.
  const SafetensorsData file = readSafetensors(path);
  REQUIRE(file.tensors.size() == a.params().size());
  bool found = false;
  for (const auto& t : file.tensors)
    found = found ||
            (t.name == "blocks.0.attn.k.weight" && t.shape == std::vector<std::int64_t>{32, 24});
  REQUIRE(found);
}

TEST_CASE("The header's bytes are pinned: key order, escaping, spacing and padding",
          "[nn][safetensors]") {
  // What the writer gave before it moved onto nlohmann/json; model files must not change.
  SafetensorsData d;
  d.metadata["fsdvln.config"] =
      "{\"dim\": 256, \"name\": \"a\\\\b\"}\n\t\x01\x1f\x7f caf\xc3\xa9 / \xe2\x82\xac";
  d.metadata["b"] = "";
  d.metadata["a key \"q\""] = "x";
  d.tensors.push_back({"x", "I64", {1}, std::string(8, '\x07')});
  d.tensors.push_back({"w\xc3\xa9", "F32", {2, 3}, std::string(24, '\x01')});
  d.tensors.push_back({"b", "F16", {3}, std::string(6, '\x02')});
  d.tensors.push_back({"a", "F32", {}, std::string(4, '\x03')});
  d.tensors.push_back({"z", "U8", {0}, std::string()});
  d.tensors.push_back({"y", "BOOL", {5}, std::string(5, '\x01')});
  const std::string header =
      std::string(R"({"__metadata__":{"a key \"q\"":"x","b":"","fsdvln.config":)") +
      R"("{\"dim\": 256, \"name\": \"a\\\\b\"}\n\t\u0001\u001f)" + "\x7f caf\xc3\xa9 / " +
      "\xe2\x82\xac" + R"("},)" + R"("x":{"dtype":"I64","shape":[1],"data_offsets":[0,8]},)" +
      R"("a":{"dtype":"F32","shape":[],"data_offsets":[8,12]},)" + "\"w\xc3\xa9\"" +
      R"(:{"dtype":"F32","shape":[2,3],"data_offsets":[12,36]},)" +
      R"("b":{"dtype":"F16","shape":[3],"data_offsets":[36,42]},)" +
      R"("z":{"dtype":"U8","shape":[0],"data_offsets":[42,42]},)" +
      R"("y":{"dtype":"BOOL","shape":[5],"data_offsets":[42,47]}})" + std::string(7, ' ');
  REQUIRE(header.size() == 464);
  const std::string bytes = encodeSafetensors(d);
  REQUIRE(bytes.substr(0, 8) == std::string("\xd0\x01\x00\x00\x00\x00\x00\x00", 8));
  REQUIRE(bytes.substr(8, header.size()) == header);
  REQUIRE(bytes.size() == 8 + header.size() + 47);
  // No metadata: no __metadata__ entry at all.
  REQUIRE(encodeSafetensors({}) == std::string("\x08\0\0\0\0\0\0\0{}      ", 16));
}

TEST_CASE("A corrupt model file is one fsd::Error line naming the file", "[nn][safetensors]") {
  const fsd::test::TempDir dir("nn-corrupt");
  Linear<float> lin(2, 2);
  ParamList<float> params;
  lin.addParams("", params);
  auto loadError = [&](const std::string& bytes) {
    const std::string path = dir / "bad.safetensors";
    fsd::writeFileAtomic(path, bytes);
    try {
      loadModel(path, params);
    } catch (const fsd::Error& e) {  // the command line turns it into exit code 1
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string path = dir / "bad.safetensors";
  std::string badJson = kFixture;
  badJson[8 + 15] = '#';
  std::string duplicate = kFixture;
  duplicate.replace(duplicate.find("\"bias\""), 6, "\"weight\"");
  duplicate.erase(duplicate.size() - 24 - 3, 2);  // keep the header length: two fewer spaces
  std::string notObject = kFixture;
  notObject.replace(8, 1, "[");
  for (const std::string& bytes : {kFixture.substr(0, 20), badJson, duplicate, notObject}) {
    const std::string e = loadError(bytes);
    CHECK_THAT(e, Catch::StartsWith(path + ": "));
    CHECK(e.find('\n') == std::string::npos);
  }
  CHECK_THAT(loadError(badJson), Catch::StartsWith(path + ": corrupt header at byte 23: "));
  CHECK(loadError(duplicate) == path + ": corrupt header: duplicate key \"weight\"");
  CHECK_THAT(loadError(notObject), Catch::StartsWith(path + ": corrupt header"));
}
