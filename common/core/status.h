// Status and Result<T>: the error currency across module boundaries.
// A Status is cheap on success (no allocation); an error carries a code and a
// message that names the thing and the value that were wrong.
#pragma once

#include <fmt/format.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>

namespace law::core {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // bad value from a caller or a user's file
  kNotFound,         // missing file, key, peer
  kCorruption,       // a file or message that fails validation
  kUnavailable,      // a resource not ready (no navigable floor, unreachable goal)
  kIoError,          // the OS refused a read or write
  kInternal,         // a bug: an invariant did not hold
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message);

  static Status Ok() { return Status(); }
  template <typename... Args>
  static Status InvalidArgument(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kInvalidArgument, fmt::format(f, std::forward<Args>(a)...));
  }
  template <typename... Args>
  static Status NotFound(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kNotFound, fmt::format(f, std::forward<Args>(a)...));
  }
  template <typename... Args>
  static Status Corruption(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kCorruption, fmt::format(f, std::forward<Args>(a)...));
  }
  template <typename... Args>
  static Status Unavailable(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kUnavailable, fmt::format(f, std::forward<Args>(a)...));
  }
  template <typename... Args>
  static Status IoError(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kIoError, fmt::format(f, std::forward<Args>(a)...));
  }
  template <typename... Args>
  static Status Internal(fmt::format_string<Args...> f, Args&&... a) {
    return Status(StatusCode::kInternal, fmt::format(f, std::forward<Args>(a)...));
  }

  bool ok() const { return rep_ == nullptr; }
  StatusCode code() const { return rep_ ? rep_->code : StatusCode::kOk; }
  const std::string& message() const;
  // "Corruption: scene.glb: chunk 1 length 999 exceeds file size 120"
  std::string ToString() const;
  // Returns a copy whose message is prefixed with `context: `.
  Status WithContext(const std::string& context) const;

 private:
  struct Rep {
    StatusCode code;
    std::string message;
  };
  std::shared_ptr<const Rep> rep_;
};

// Holds either a value or an error Status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.ok()) status_ = Status::Internal("Result constructed from an OK status");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace law::core

// Propagates an error Status from an expression returning Status.
#define LAW_RETURN_IF_ERROR(expr)         \
  do {                                    \
    ::law::core::Status _law_st = (expr); \
    if (!_law_st.ok()) return _law_st;    \
  } while (0)

#define LAW_CONCAT_INNER(a, b) a##b
#define LAW_CONCAT(a, b) LAW_CONCAT_INNER(a, b)
// Declares `lhs` from a Result<T> expression, or returns its error Status.
#define LAW_ASSIGN_OR_RETURN(lhs, expr) LAW_ASSIGN_OR_RETURN_IMPL(LAW_CONCAT(_law_res_, __LINE__), lhs, expr)
#define LAW_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()
