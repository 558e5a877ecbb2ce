// Curb's single error vocabulary: gRPC-like status codes, a Status value and Result<T>.
// The same numeric codes travel on the wire (curb_msgs StatusCode constants).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace curb {

/// Status codes with gRPC's numbering, so that a code means the same in C++, on the wire
/// and in logs. Only codes Curb produces are documented with their use.
enum class StatusCode : std::int32_t {
  kOk = 0,                  ///< Request processed.
  kCancelled = 1,           ///< The caller cancelled the operation.
  kUnknown = 2,             ///< An error whose cause could not be classified.
  kInvalidArgument = 3,     ///< Malformed input: file, row, field, message or config value.
  kDeadlineExceeded = 4,    ///< The deadline passed before a result was produced.
  kNotFound = 5,            ///< A named file, vehicle, frame or key does not exist.
  kAlreadyExists = 6,       ///< Something to be created exists already.
  kPermissionDenied = 7,    ///< The caller may not do this.
  kResourceExhausted = 8,   ///< A bounded queue or size limit was exceeded.
  kFailedPrecondition = 9,  ///< The system is not in a state to do this (e.g. model mismatch).
  kAborted = 10,            ///< The operation was aborted (e.g. shutdown while pending).
  kOutOfRange = 11,         ///< A value lies outside the supported range.
  kUnimplemented = 12,      ///< The operation is not supported by this build or backend.
  kInternal = 13,           ///< An invariant of Curb itself was broken.
  kUnavailable = 14,        ///< The server cannot be reached or is not ready.
  kDataLoss = 15,           ///< Unrecoverable data corruption.
};

/// Returns the canonical upper-case name of a code, e.g. "INVALID_ARGUMENT".
std::string_view StatusCodeName(StatusCode code);

/// Parses a canonical name back into a code; std::nullopt for an unknown name.
std::optional<StatusCode> StatusCodeFromName(std::string_view name);

/// Returns the code for a wire value; kUnknown for values outside 0..15.
StatusCode StatusCodeFromInt(std::int32_t value);

/// The outcome of an operation: a code and, unless OK, a message that names what failed and where.
class [[nodiscard]] Status {
 public:
  /// An OK status.
  Status() = default;
  /// A status with the given code and message; the message should name what and where.
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  /// Returns an OK status.
  static Status Ok() { return Status(); }

  /// True when the code is kOk.
  bool ok() const { return code_ == StatusCode::kOk; }
  /// The status code.
  StatusCode code() const { return code_; }
  /// The human-readable message (empty for OK).
  const std::string& message() const { return message_; }
  /// "CODE: message" (or "OK").
  std::string ToString() const;

  /// Returns a copy whose message is prefixed by `context + ": "`.
  Status WithContext(std::string_view context) const;

  friend bool operator==(const Status& a, const Status& b) {
    return a.code_ == b.code_ && a.message_ == b.message_;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// Convenience constructors, one per code Curb produces.
Status InvalidArgumentError(std::string message);
Status NotFoundError(std::string message);
Status FailedPreconditionError(std::string message);
Status OutOfRangeError(std::string message);
Status DeadlineExceededError(std::string message);
Status ResourceExhaustedError(std::string message);
Status UnavailableError(std::string message);
Status InternalError(std::string message);
Status DataLossError(std::string message);
Status UnimplementedError(std::string message);
Status AbortedError(std::string message);

/// Either a value of type T or a non-OK Status. Used at every API boundary.
template <typename T>
class [[nodiscard]] Result {
 public:
  /// A successful result holding `value`.
  Result(T value) : storage_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  /// A failed result; `status` must not be OK (an OK status becomes kInternal).
  Result(Status status)  // NOLINT(google-explicit-constructor)
      : storage_(status.ok() ? InternalError("Result constructed from an OK status without a value")
                             : std::move(status)) {}

  /// True when a value is held.
  bool ok() const { return std::holds_alternative<T>(storage_); }
  /// The status: OK when a value is held.
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(storage_); }

  /// The value; must only be called when ok().
  const T& value() const& { return std::get<T>(storage_); }
  T& value() & { return std::get<T>(storage_); }
  T&& value() && { return std::get<T>(std::move(storage_)); }

  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<T, Status> storage_;
};

}  // namespace curb

/// Evaluates `expr` (a Status); returns it from the enclosing function when not OK.
#define CURB_RETURN_IF_ERROR(expr)          \
  do {                                      \
    ::curb::Status curb_status_ = (expr);   \
    if (!curb_status_.ok()) return curb_status_; \
  } while (false)

#define CURB_CONCAT_INNER_(a, b) a##b
#define CURB_CONCAT_(a, b) CURB_CONCAT_INNER_(a, b)
/// Evaluates `rexpr` (a Result<T>); on error returns its status, else moves the value into `lhs`.
#define CURB_ASSIGN_OR_RETURN(lhs, rexpr) \
  CURB_ASSIGN_OR_RETURN_IMPL_(CURB_CONCAT_(curb_result_, __LINE__), lhs, rexpr)
#define CURB_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, rexpr) \
  auto tmp = (rexpr);                                \
  if (!tmp.ok()) return tmp.status();                \
  lhs = std::move(tmp).value()

/// Evaluates `expr` (a Status); when not OK returns it from the enclosing function with
/// `context + ": "` in front of its message and its code unchanged (Status::WithContext).
/// `context` (convertible to std::string_view) is evaluated only on error.
#define CURB_RETURN_IF_ERROR_CTX(expr, context)                       \
  do {                                                                \
    ::curb::Status curb_status_ = (expr);                             \
    if (!curb_status_.ok()) return curb_status_.WithContext(context); \
  } while (false)

/// CURB_ASSIGN_OR_RETURN whose error is returned with `context + ": "` in front of its message
/// and its code unchanged (Status::WithContext). `context` is evaluated only on error.
#define CURB_ASSIGN_OR_RETURN_CTX(lhs, rexpr, context) \
  CURB_ASSIGN_OR_RETURN_CTX_IMPL_(CURB_CONCAT_(curb_result_, __LINE__), lhs, rexpr, context)
#define CURB_ASSIGN_OR_RETURN_CTX_IMPL_(tmp, lhs, rexpr, context) \
  auto tmp = (rexpr);                                            \
  if (!tmp.ok()) return tmp.status().WithContext(context);       \
  lhs = std::move(tmp).value()
