// The CSV rule set (docs/formats.md#csv-files), one test per rule. The readers of each format
// (dataset_test, eval_inputs_test, distance_samples_test, inputs_test, master_test) test what
// their records mean.
#include "stereomap/io/csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "stereomap/core/number_text.h"

namespace stereomap::io {
namespace {

using Fields = std::vector<std::string>;

CsvFile parse(std::string_view text, CsvFormat format = {}) {
  return CsvFile::parse("f.csv", text, format);
}

// The records' fields, one vector a record.
std::vector<Fields> fields_of(const CsvFile& csv) {
  std::vector<Fields> out;
  for (const CsvRecord& r : csv.records()) out.push_back(r.fields);
  return out;
}

TEST(Csv, CommasSeparateFieldsAndEmptyFieldsCount) {
  const CsvFile csv = parse("h\n1,2,3\n,,\n4,\n", {CsvHeader::kRequired});
  EXPECT_EQ(fields_of(csv), (std::vector<Fields>{{"1", "2", "3"}, {"", "", ""}, {"4", ""}}));
}

TEST(Csv, FieldsAreTrimmedOfSpacesTabsAndCarriageReturnsButNotInside) {
  const CsvFile csv = parse("  a ,\tb\t, c d \r\n", {CsvHeader::kNone});
  EXPECT_EQ(fields_of(csv), (std::vector<Fields>{{"a", "b", "c d"}}));
}

TEST(Csv, CrlfLinesReadAsLfLines) {
  const CsvFile crlf = parse("x,y\r\n1,2\r\n\r\n3,4\r\n");
  const CsvFile lf = parse("x,y\n1,2\n\n3,4\n");
  EXPECT_EQ(fields_of(crlf), fields_of(lf));
  ASSERT_TRUE(crlf.header().has_value());
  EXPECT_EQ(crlf.header()->fields, (Fields{"x", "y"}));
  EXPECT_EQ(crlf.records()[1].line, 4);
}

TEST(Csv, HashStartsACommentToTheEndOfTheLine) {
  const CsvFile csv = parse("# settings: a=1\nx,y\n1,2 # the first\n  # indented\n3,4#\n");
  EXPECT_EQ(fields_of(csv), (std::vector<Fields>{{"1", "2"}, {"3", "4"}}));
  ASSERT_EQ(csv.comments().size(), 2u);  // whole-line comments only, trimmed, with their lines
  EXPECT_EQ(csv.comments()[0].line, 1);
  EXPECT_EQ(csv.comments()[0].text, "settings: a=1");
  EXPECT_EQ(csv.comments()[1].line, 4);
  EXPECT_EQ(csv.comments()[1].text, "indented");
}

TEST(Csv, BlankLinesAreSkippedAndLineNumbersCountEveryLine) {
  const CsvFile csv = parse("\nx\n \t\n\n7\n");
  ASSERT_TRUE(csv.header().has_value());
  EXPECT_EQ(csv.header()->line, 2);
  ASSERT_EQ(csv.records().size(), 1u);
  EXPECT_EQ(csv.records()[0].line, 5);
}

TEST(Csv, NoQuoting) {
  const CsvFile csv = parse("\"a,b\",'c'\n", {CsvHeader::kNone});
  EXPECT_EQ(fields_of(csv), (std::vector<Fields>{{"\"a", "b\"", "'c'"}}));
}

TEST(Csv, OnlyTheLastLineWithoutItsNewlineIsUnterminated) {
  const CsvFile cut = parse("x\n1\n2", {CsvHeader::kRequired});
  ASSERT_EQ(cut.records().size(), 2u);
  EXPECT_FALSE(cut.records()[0].unterminated);
  EXPECT_TRUE(cut.records()[1].unterminated);
  EXPECT_FALSE(parse("x\n1\n2\n").records()[1].unterminated);
  // A trailing comment or blank line without a newline leaves the record before it whole.
  EXPECT_FALSE(parse("x\n1\n# end").records()[0].unterminated);
}

TEST(Csv, HeaderRequiredIsTheFirstRecordNoneHasNone) {
  const CsvFile required = parse("# c\n1,2\n3,4\n", {CsvHeader::kRequired});
  ASSERT_TRUE(required.header().has_value());
  EXPECT_EQ(required.header()->fields, (Fields{"1", "2"}));
  EXPECT_EQ(required.records().size(), 1u);
  const CsvFile none = parse("a,b\n3,4\n", {CsvHeader::kNone});
  EXPECT_FALSE(none.header().has_value());
  EXPECT_EQ(none.records().size(), 2u);
  EXPECT_FALSE(parse("# only\n\n").header().has_value());
}

TEST(Csv, OptionalHeaderIsAFirstRecordWhoseFirstFieldIsNotANumber) {
  const CsvFormat optional{CsvHeader::kOptional};
  EXPECT_TRUE(parse("frame,time_s\n1,2\n", optional).header().has_value());
  EXPECT_FALSE(parse("1,2\n3,4\n", optional).header().has_value());
  // Only the first record: a word later on is a bad record, not a header.
  const CsvFile late = parse("1,2\nx,y\n", optional);
  EXPECT_FALSE(late.header().has_value());
  EXPECT_EQ(late.records().size(), 2u);
  // A first record that starts with a number but goes wrong later is data, not a header.
  EXPECT_FALSE(parse("1,abc\n", optional).header().has_value());
}

TEST(Csv, LooseSeparatorsAreRunsOfCommasSemicolonsAndBlanks) {
  const CsvFile csv = parse("1,2\n3;4\n5\t6\n7  8\n,9 ;, 10,\n;,\n",
                            {CsvHeader::kNone, CsvSeparator::kCommasSemicolonsBlanks});
  EXPECT_EQ(fields_of(csv), (std::vector<Fields>{
                                {"1", "2"}, {"3", "4"}, {"5", "6"}, {"7", "8"}, {"9", "10"}}));
}

TEST(Csv, ColumnsByHeaderName) {
  const CsvFile csv = parse("b, a ,extra\n1,2,3\n");
  EXPECT_EQ(csv.column("a"), 1u);
  EXPECT_EQ(csv.column("b"), 0u);
  EXPECT_FALSE(csv.column("c").has_value());
  const char* const a_b[] = {"a", "b"};
  const char* const a_c[] = {"a", "c"};
  const char* const a[] = {"a"};
  EXPECT_TRUE(csv.require_columns(a_b, "a,b").is_ok());  // order free, extras ignored
  EXPECT_EQ(csv.positions(a_b), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(csv.require_columns(a_c, "a,c").message(),
            "f.csv:1: header lacks column c (expected a,c)");
  EXPECT_EQ(parse("a,b,a\n").require_columns(a, "a").message(),
            "f.csv:1: header has column a twice");
  EXPECT_TRUE(parse("a,b,,\n").require_columns(a, "a").is_ok());  // unnamed ones may repeat
  EXPECT_EQ(parse("# nothing\n").require_columns(a, "a,b").message(),
            "f.csv: no header line (expected a,b)");
}

TEST(Csv, ErrorsNameFileLineColumnAndQuoteTheFieldOnOneLine) {
  const CsvFile csv = parse("x,y\n\n1,2\r5\n4\n");
  const CsvRecord& bad = csv.records()[0];
  EXPECT_EQ(csv.number(bad, 1, "y").status().message(),
            "f.csv:3: y = \"2\\r5\": not a finite number");
  EXPECT_EQ(*csv.number(bad, 0, "x"), 1.0);
  const std::size_t at[] = {0, 1};
  const char* const names[] = {"x", "y"};
  double out[2] = {0, 0};
  EXPECT_EQ(csv.numbers(bad, at, names, out).message(), "f.csv:3: y = \"2\\r5\": not a finite number");
  EXPECT_EQ(out[0], 1.0);
  EXPECT_EQ(csv.error(bad.line, "odd").message(), "f.csv:3: odd");
  const CsvRecord& short_one = csv.records()[1];
  EXPECT_TRUE(csv.check_fields_match_header(bad).is_ok());
  EXPECT_EQ(csv.check_fields_match_header(short_one).message(),
            "f.csv:4: has 1 fields, the header has 2");
  EXPECT_TRUE(csv.check_field_count(bad, 2, "a, b").is_ok());
  EXPECT_EQ(csv.check_field_count(short_one, 2, "a, b").message(),
            "f.csv:4: has 1 fields, expected 2 (a, b)");
}

TEST(Csv, NumbersAreFiniteDecimalsWithAnOptionalSign) {
  double v = 0;
  for (auto [text, value] : std::vector<std::pair<std::string, double>>{
           {"12", 12}, {"-12.5", -12.5}, {"+3", 3}, {".5", 0.5}, {"5.", 5}, {"1e3", 1000},
           {"-0", 0}, {"1E-2", 0.01}}) {
    EXPECT_TRUE(parse_number(text, v)) << text;
    EXPECT_EQ(v, value) << text;
  }
  for (const char* bad : {"", " 1", "1 ", "nan", "inf", "-inf", "1e999", "0x10", "1,5", "2x",
                          "+", "+-1", "++1", "-", "1e", "."}) {
    EXPECT_FALSE(parse_number(bad, v)) << bad;
  }
  std::int64_t i = 0;
  EXPECT_TRUE(parse_integer("+9223372036854775807", i));
  EXPECT_EQ(i, 9223372036854775807);
  EXPECT_TRUE(parse_integer("-4", i));
  EXPECT_EQ(i, -4);
  for (const char* bad : {"", "9223372036854775808", "1.0", "1e3", " 1", "+-1"}) {
    EXPECT_FALSE(parse_integer(bad, i)) << bad;
  }
}

TEST(Csv, ReadNamesTheFileAndSplitsAsParseDoes) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("stereomap_csv_test_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path, std::ios::binary) << "x,y\r\n1,2";
  auto csv = CsvFile::read(path, {});
  ASSERT_TRUE(csv.has_value()) << csv.status().message();
  EXPECT_EQ(csv->name(), path.string());
  EXPECT_EQ(fields_of(*csv), (std::vector<Fields>{{"1", "2"}}));
  EXPECT_TRUE(csv->records()[0].unterminated);
  std::filesystem::remove(path);
  auto missing = CsvFile::read(path, {});
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.status().message().find(path.string()), std::string::npos);
}

}  // namespace
}  // namespace stereomap::io
