#include "stereomap/io/csv.h"

#include <algorithm>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/core/number_text.h"

namespace stereomap::io {

namespace {

// Blanks: what a field is trimmed of. CR is one, so a CRLF line end needs no rule of its own.
constexpr std::string_view kBlanks = " \t\r";
constexpr std::string_view kLooseSeparators = ",; \t\r";

std::string_view trimmed(std::string_view s) {
  const auto b = s.find_first_not_of(kBlanks);
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(kBlanks) - b + 1);
}

std::vector<std::string> split_fields(std::string_view line, CsvSeparator separator) {
  std::vector<std::string> fields;
  if (separator == CsvSeparator::kComma) {
    for (std::size_t at = 0;;) {
      const std::size_t comma = line.find(',', at);
      fields.emplace_back(trimmed(line.substr(at, comma - at)));
      if (comma == std::string_view::npos) break;
      at = comma + 1;
    }
    return fields;
  }
  for (std::size_t at = line.find_first_not_of(kLooseSeparators); at != std::string_view::npos;) {
    const std::size_t end = line.find_first_of(kLooseSeparators, at);
    fields.emplace_back(line.substr(at, end - at));
    at = line.find_first_not_of(kLooseSeparators, end);
  }
  return fields;
}

}  // namespace

Expected<CsvFile> CsvFile::read(const std::filesystem::path& path, const CsvFormat& format) {
  auto text = read_file(path);
  if (!text) return text.status();
  return parse(path.string(), *text, format);
}

CsvFile CsvFile::parse(std::string name, std::string_view text, const CsvFormat& format) {
  CsvFile file;
  file.name_ = std::move(name);
  int number = 0;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t newline = text.find('\n', at);
    const bool unterminated = newline == std::string_view::npos;
    std::string_view line = text.substr(at, unterminated ? std::string_view::npos : newline - at);
    at = unterminated ? text.size() : newline + 1;
    ++number;
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) {
      if (trimmed(line.substr(0, hash)).empty()) {
        file.comments_.push_back({number, std::string(trimmed(line.substr(hash + 1)))});
        continue;
      }
      line = line.substr(0, hash);
    }
    if (trimmed(line).empty()) continue;
    CsvRecord record{number, split_fields(line, format.separator), unterminated};
    if (record.fields.empty()) continue;  // only separators, with kCommasSemicolonsBlanks
    double first = 0;
    const bool is_header =
        !file.header_ && file.records_.empty() &&
        (format.header == CsvHeader::kRequired ||
         (format.header == CsvHeader::kOptional && !parse_number(record.fields[0], first)));
    if (is_header) {
      file.header_ = std::move(record);
    } else {
      file.records_.push_back(std::move(record));
    }
  }
  return file;
}

std::optional<std::size_t> CsvFile::column(std::string_view name) const {
  if (!header_) return std::nullopt;
  for (std::size_t i = 0; i < header_->fields.size(); ++i) {
    if (header_->fields[i] == name) return i;
  }
  return std::nullopt;
}

Status CsvFile::require_columns(std::span<const char* const> names,
                                std::string_view expected) const {
  if (!header_) {
    return Status::error(name_ + ": no header line (expected " + std::string(expected) + ")");
  }
  // Sorted, so that a header of a million fields costs no more than reading it. Unnamed
  // columns (a spreadsheet's trailing commas) may repeat.
  std::vector<std::string_view> sorted(header_->fields.begin(), header_->fields.end());
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    if (!sorted[i].empty() && sorted[i] == sorted[i - 1]) {
      return error(header_->line, "header has column " + field_text(sorted[i]) + " twice");
    }
  }
  for (std::string_view need : names) {
    if (!column(need)) {
      return error(header_->line, "header lacks column " + std::string(need) + " (expected " +
                                 std::string(expected) + ")");
    }
  }
  return Status::ok();
}

std::vector<std::size_t> CsvFile::positions(std::span<const char* const> names) const {
  std::vector<std::size_t> at;
  for (const char* name : names) at.push_back(column(name).value());
  return at;
}

Status CsvFile::error(int line, std::string_view what) const {
  return Status::error(name_ + ":" + std::to_string(line) + ": " + std::string(what));
}

Status CsvFile::field_error(const CsvRecord& record, std::size_t index, std::string_view column,
                            std::string_view why) const {
  return error(record.line, std::string(column) + " = \"" + field_text(record.fields[index]) +
                                "\": " + std::string(why));
}

Status CsvFile::check_fields_match_header(const CsvRecord& record) const {
  const std::size_t want = header_ ? header_->fields.size() : 0;
  if (record.fields.size() == want) return Status::ok();
  return error(record.line, "has " + std::to_string(record.fields.size()) +
                                " fields, the header has " + std::to_string(want));
}

Status CsvFile::check_field_count(const CsvRecord& record, std::size_t count,
                                  std::string_view what) const {
  if (record.fields.size() == count) return Status::ok();
  return error(record.line, "has " + std::to_string(record.fields.size()) +
                                " fields, expected " + std::to_string(count) + " (" +
                                std::string(what) + ")");
}

Expected<double> CsvFile::number(const CsvRecord& record, std::size_t index,
                                 std::string_view column) const {
  double v = 0;
  if (!parse_number(record.fields[index], v)) {
    return field_error(record, index, column, "not a finite number");
  }
  return v;
}

Status CsvFile::numbers(const CsvRecord& record, std::span<const std::size_t> at,
                        std::span<const char* const> names, std::span<double> out) const {
  for (std::size_t k = 0; k < at.size(); ++k) {
    auto v = number(record, at[k], names[k]);
    if (!v) return v.status();
    out[k] = *v;
  }
  return Status::ok();
}

}  // namespace stereomap::io
