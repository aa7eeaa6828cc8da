#pragma once
// Status and Expected<T>: how user-input and environment errors travel to the boundary.
// Messages name the field or file, the value and the rule, e.g.
// "matcher.max_disparity = 0: must be in [1, 255]". The CLI prints them as one line.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace stereomap {

class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status ok() { return {}; }
  static Status error(std::string message) { return Status(std::move(message), true); }

  [[nodiscard]] bool is_ok() const { return !failed_; }
  explicit operator bool() const { return !failed_; }
  [[nodiscard]] const std::string& message() const { return message_; }

  /// Prefixes the message with context ("left.png: " + message); no-op when ok.
  Status with_context(const std::string& context) && {
    if (failed_) message_ = context + ": " + message_;
    return std::move(*this);
  }
  Status with_context(const std::string& context) const& {
    return Status(*this).with_context(context);
  }

 private:
  Status(std::string message, bool failed) : message_(std::move(message)), failed_(failed) {}
  std::string message_;
  bool failed_ = false;
};

/// Either a value or a failed Status.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : state_(std::move(value)) {}  // NOLINT: implicit by design
  Expected(Status status) : state_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(state_).is_ok() && "Expected made from an ok Status");
  }

  [[nodiscard]] bool has_value() const { return std::holds_alternative<T>(state_); }
  explicit operator bool() const { return has_value(); }
  [[nodiscard]] T& value() & { return std::get<T>(state_); }
  [[nodiscard]] const T& value() const& { return std::get<T>(state_); }
  [[nodiscard]] T&& value() && { return std::get<T>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  /// The error; an ok Status when a value is held. A reference, so that
  /// `const std::string& m = e.status().message()` does not dangle.
  [[nodiscard]] const Status& status() const {
    return has_value() ? ok_status_ : std::get<Status>(state_);
  }

 private:
  std::variant<T, Status> state_;
  static inline const Status ok_status_{};
};

/// Returns from the calling function when `expr` (a Status) failed.
#define STEREOMAP_RETURN_IF_ERROR(expr)              \
  do {                                               \
    ::stereomap::Status stereomap_status_ = (expr);  \
    if (!stereomap_status_) return stereomap_status_; \
  } while (false)

}  // namespace stereomap
