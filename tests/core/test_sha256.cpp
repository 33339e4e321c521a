#include <catch2/catch.hpp>
#include <fstream>

#include "core/sha256.h"
#include "support/error_of.h"
#include "support/support.h"

using fsd::test::errorOf;

// The FIPS 180-4 examples, and a message that ends exactly where the length no longer fits in
// its last block (56 bytes), where padding mistakes show.
TEST_CASE("sha256 gives the published digests", "[core][sha256]") {
  CHECK(fsd::sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(fsd::sha256Hex("abc") ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(fsd::sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(fsd::sha256Hex(std::string(1000000, 'a')) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("sha256File reads in blocks what sha256Hex digests whole, and names a bad file",
          "[core][sha256]") {
  fsd::test::TempDir dir("sha256");
  // Larger than one read block, not a multiple of it.
  std::string bytes;
  for (int i = 0; i < 200000; ++i) bytes += static_cast<char>(i * 7 % 251);
  std::ofstream(dir / "f.bin", std::ios::binary) << bytes;
  CHECK(fsd::sha256File(dir / "f.bin") == fsd::sha256Hex(bytes));
  CHECK(errorOf([&] { fsd::sha256File(dir / "none"); }) ==
        dir / "none" + ": cannot open: No such file or directory");
  CHECK(errorOf([&] { fsd::sha256File(dir.str()); }) ==
        dir.str() + ": expected a file, got a directory");
}
