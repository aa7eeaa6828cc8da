#pragma once
// Helpers of the tests: an error as the text that a test expects of it; names that read back.

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>

#include "stereomap/core/status.h"

namespace stereomap {

/// The message of the error that `e` holds; "(accepted)" when it holds a value, which no
/// expected message equals.
template <typename T>
std::string error_message(const Expected<T>& e) {
  return e.has_value() ? std::string("(accepted)") : e.status().message();
}

/// Whether each of `values` reads back as itself from its name: parse(to_string(v)), for an
/// enum's names. For EXPECT_TRUE; a failure names the first value that did not.
template <typename E, typename Parse>
::testing::AssertionResult names_round_trip(std::initializer_list<E> values, Parse&& parse) {
  for (E v : values) {
    const std::string name(to_string(v));
    const auto back = parse(name);
    if (!back.has_value()) {
      return ::testing::AssertionFailure() << "'" << name << "': " << back.status().message();
    }
    if (*back != v) return ::testing::AssertionFailure() << "'" << name << "' reads back as another";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace stereomap
