#include "core/table.h"

#include <algorithm>

#include "core/error.h"

namespace fsd {

Table::Table(std::vector<Column> columns) : columns_(std::move(columns)) {}

void Table::addRow(std::vector<std::string> cells) {
  if (cells.size() > columns_.size()) {
    throw Error("table: a row of " + std::to_string(cells.size()) + " cells for " +
                std::to_string(columns_.size()) + " columns");
  }
  cells.resize(columns_.size());
  rows_.push_back(std::move(cells));
}

std::string Table::text() const {
  std::vector<std::size_t> width(columns_.size());
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    width[c] = std::max<std::size_t>(static_cast<std::size_t>(std::max(0, columns_[c].min_width)),
                                     columns_[c].header.size());
    for (const auto& row : rows_) width[c] = std::max(width[c], row[c].size());
  }
  std::string out;
  auto line = [&](auto cellOf) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      if (c) out.append(static_cast<std::size_t>(std::max(0, columns_[c].gap)), ' ');
      const std::string& cell = cellOf(c);
      const std::size_t pad = width[c] - cell.size();
      const bool last = c + 1 == columns_.size();
      if (columns_[c].align == Align::Right) {
        out.append(pad, ' ');
        out += cell;
      } else {
        out += cell;
        if (!last) out.append(pad, ' ');
      }
    }
    out += '\n';
  };
  line([&](std::size_t c) -> const std::string& { return columns_[c].header; });
  for (const auto& row : rows_) line([&](std::size_t c) -> const std::string& { return row[c]; });
  return out;
}

namespace {
std::string markdownCell(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|')
      out += "\\|";
    else if (ch == '\n')
      out += ' ';
    else
      out += ch;
  }
  return out;
}
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}
}  // namespace

std::string Table::markdown() const {
  std::string out = "|";
  for (const Column& c : columns_) out += " " + markdownCell(c.header) + " |";
  out += "\n|";
  for (const Column& c : columns_) out += c.align == Align::Right ? "---:|" : "---|";
  out += "\n";
  for (const auto& row : rows_) {
    out += "|";
    for (const std::string& cell : row) out += " " + markdownCell(cell) + " |";
    out += "\n";
  }
  return out;
}

std::string Table::csv() const {
  std::string out;
  for (std::size_t c = 0; c < columns_.size(); ++c)
    out += (c ? "," : "") + csvField(columns_[c].header);
  out += "\n";
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + csvField(row[c]);
    out += "\n";
  }
  return out;
}

}  // namespace fsd
