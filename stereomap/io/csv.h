#pragma once
// The CSV files stereomap reads (poses.csv and sonar.csv of a data set, gt/doorways.csv, the
// odometry file of `run --poses`, the samples of `fit-distance`, the master's gaps.csv), split
// into records by one rule set, docs/formats.md#csv-files:
// - lines end at LF; a CR is a blank, so CRLF files read the same; the last line may lack its
//   newline, and is then marked `unterminated` (a file being appended may end in half a line);
// - `#` starts a comment, to the end of the line; blank lines and comment lines are skipped
//   (comment lines are kept for the formats that carry settings in them, sonar.csv);
// - fields are separated by commas and trimmed of blanks (spaces, tabs, CR); `a,,b` is three
//   fields; no quoting (no field of ours holds a comma or a `#`);
// - the header, where a format has one, is the first record; columns are found by name;
// - numbers are read by parse_number (stereomap/core/number_text.h);
// - errors are one line, `FILE:LINE: COLUMN = "TEXT": what is wrong`.
// What a record means (how many fields, which values) is the format's reader's business.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stereomap/core/status.h"

namespace stereomap::io {

/// How a format separates its fields.
enum class CsvSeparator {
  kComma,  ///< each comma ends a field; fields are trimmed of blanks (every format but one)
  /// Any run of commas, semicolons and blanks is one separator, so there are no empty fields:
  /// fit-distance's samples, typed by hand or exported by a spreadsheet in any locale.
  kCommasSemicolonsBlanks,
};

/// Whether a format's files start with a header line.
enum class CsvHeader {
  kNone,      ///< every record is data (gaps.csv)
  kRequired,  ///< the first record is the header
  kOptional,  ///< the first record is the header when its first field is not a number
};

/// The two choices a format makes; everything else is the same for all CSV files.
struct CsvFormat {
  CsvHeader header = CsvHeader::kRequired;
  CsvSeparator separator = CsvSeparator::kComma;
};

/// A line with fields: neither blank nor only a comment.
struct CsvRecord {
  int line = 0;                     ///< 1-based line number in the file
  std::vector<std::string> fields;  ///< at least one; trimmed
  bool unterminated = false;        ///< the file's last line, without its newline
};

/// A line holding only a comment.
struct CsvComment {
  int line = 0;      ///< 1-based line number in the file
  std::string text;  ///< what follows the `#`, trimmed
};

/// A CSV file split by the rules above: its header (when the format and the file have one),
/// the records after it, and its comment lines, each with its line number.
class CsvFile {
 public:
  /// Reads and splits `path`; fails only when it cannot be read (read_file's message: a FIFO or
  /// a folder is refused before it is opened).
  static Expected<CsvFile> read(const std::filesystem::path& path, const CsvFormat& format);
  /// Splits `text` as read() does; messages name the file `name`.
  static CsvFile parse(std::string name, std::string_view text, const CsvFormat& format);

  const std::string& name() const { return name_; }
  const std::optional<CsvRecord>& header() const { return header_; }
  const std::vector<CsvRecord>& records() const { return records_; }
  const std::vector<CsvComment>& comments() const { return comments_; }

  /// The header's position of column `name`, or nullopt when the header (or the file) has none.
  std::optional<std::size_t> column(std::string_view name) const;
  /// OK when the header names each of `names`, and no column twice; otherwise
  /// "FILE:LINE: header lacks column NAME (expected EXPECTED)", "FILE:LINE: header has column
  /// NAME twice" or "FILE: no header line (expected EXPECTED)".
  Status require_columns(std::span<const char* const> names, std::string_view expected) const;
  /// The header's positions of `names`, each of which it has (require_columns() said so).
  std::vector<std::size_t> positions(std::span<const char* const> names) const;

  /// "FILE:LINE: what".
  Status error(int line, std::string_view what) const;
  /// "FILE:LINE: COLUMN = "TEXT": why", the field quoted on one line (field_text).
  Status field_error(const CsvRecord& record, std::size_t index, std::string_view column,
                     std::string_view why) const;
  /// OK when `record` has as many fields as the header; else "FILE:LINE: has N fields, the
  /// header has M".
  Status check_fields_match_header(const CsvRecord& record) const;
  /// OK when `record` has `count` fields; else "FILE:LINE: has N fields, expected COUNT (WHAT)".
  Status check_field_count(const CsvRecord& record, std::size_t count, std::string_view what) const;
  /// Field `index` of `record` (which has it) as a finite number, or field_error(..., "not a
  /// finite number").
  Expected<double> number(const CsvRecord& record, std::size_t index,
                          std::string_view column) const;
  /// number() of the fields at `at` (named `names`) into `out`, all three the same size; the
  /// first field that is not a number fails.
  Status numbers(const CsvRecord& record, std::span<const std::size_t> at,
                 std::span<const char* const> names, std::span<double> out) const;

 private:
  std::string name_;
  std::optional<CsvRecord> header_;
  std::vector<CsvRecord> records_;
  std::vector<CsvComment> comments_;
};

}  // namespace stereomap::io
