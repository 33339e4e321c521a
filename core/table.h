// One table type for everything printed in rows and columns (bench figures, data set checks,
// later the evaluation tables): the same rows come out as aligned text for people, Markdown for
// papers and READMEs, and CSV for spreadsheets and scripts.
#pragma once

#include <string>
#include <vector>

namespace fsd {

class Table {
 public:
  enum class Align { Left, Right };
  struct Column {
    std::string header;
    Align align = Align::Right;
    int min_width = 0;  // text: a column is as wide as its widest cell, and at least this
    int gap = 1;        // text: spaces before the column (ignored for the first)
  };

  explicit Table(std::vector<Column> columns);
  // Cells are already formatted (the caller chooses decimals); fewer cells than columns are
  // padded with empty ones, more are an error.
  void addRow(std::vector<std::string> cells);

  std::size_t rows() const { return rows_.size(); }
  const std::vector<Column>& columns() const { return columns_; }
  const std::vector<std::vector<std::string>>& cells() const { return rows_; }

  // Header line, then one line per row, each ending in '\n'; a left-aligned last column is not
  // padded, so that no line ends in spaces.
  std::string text() const;
  // GitHub-flavoured Markdown: header, alignment row, rows; '|' in a cell is escaped.
  std::string markdown() const;
  // RFC 4180: fields with a comma, a quote or a line break are quoted, quotes doubled.
  std::string csv() const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace fsd
