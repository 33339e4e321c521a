#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/table.h"
#include "core/text.h"

using fsd::Table;

namespace {
Table sample() {
  Table t({{"split", Table::Align::Left, 6, 1},
           {"SR %", Table::Align::Right, 0, 2},
           {"note", Table::Align::Left, 0, 2}});
  t.addRow({"train", "99.50", "all, fine"});
  t.addRow({"val_unseen", "7", "say \"hi\""});
  return t;
}
}  // namespace

TEST_CASE("table text aligns columns to the widest cell and the minimum", "[core][table]") {
  CHECK(sample().text() ==
        "split        SR %  note\n"
        "train       99.50  all, fine\n"
        "val_unseen      7  say \"hi\"\n");
}

TEST_CASE("table markdown and csv come from the same rows", "[core][table]") {
  Table t = sample();
  t.addRow({"a|b"});
  CHECK(t.markdown() ==
        "| split | SR % | note |\n"
        "|---|---:|---|\n"
        "| train | 99.50 | all, fine |\n"
        "| val_unseen | 7 | say \"hi\" |\n"
        "| a\\|b |  |  |\n");
  CHECK(t.csv() ==
        "split,SR %,note\n"
        "train,99.50,\"all, fine\"\n"
        "val_unseen,7,\"say \"\"hi\"\"\"\n"
        "a|b,,\n");
}

TEST_CASE("a row with too many cells is refused", "[core][table]") {
  Table t({{"a"}});
  CHECK_THROWS_AS(t.addRow({"1", "2"}), fsd::Error);
}

TEST_CASE("format and fixed print like printf", "[core][text]") {
  CHECK(fsd::format("%-5s|%6.2f|%lld", "ab", 3.14159, 12345678901LL) == "ab   |  3.14|12345678901");
  CHECK(fsd::format("%s", std::string(1000, 'x').c_str()).size() == 1000);
  CHECK(fsd::fixed(12.345) == "12.3");
  CHECK(fsd::fixed(-0.5, 0) == "-0");
}
