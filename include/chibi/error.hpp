#pragma once
/// @file error.hpp
/// @brief The one exception type of chibi and its stable error codes.
///
/// Every throw site in the library throws chibi::Error (or a subclass) with a message of the form
/// `chibi::<function>: <what> at <where> (<expected> vs <got>)`. Tests assert on code() and on
/// the message; the codes are stable across versions.

#include <stdexcept>
#include <string>
#include <sstream>
#include <utility>

namespace chibi {

/// @brief Stable category of a chibi::Error.
enum class ErrorCode {
  invalid_argument,  ///< a parameter that makes no sense (rho_H <= 1, NaN, wrong shape, ...)
  invalid_mesh,      ///< the mesh violates a precondition (empty, index out of range, non-finite)
  invalid_skeleton,  ///< the skeleton is not usable (cycle, zero-length bone, missing label)
  parse_error,       ///< a file could not be parsed (names file and line/element)
  io_error,          ///< a file could not be opened, read or written
  solver_failure,    ///< a linear system could not be factorized/solved or produced non-finite values
  embedding_failed,  ///< no trustworthy skeleton embedding was found
  unsupported        ///< a valid input that this version does not handle
};

/// @brief Human-readable name of an error code ("parse_error", ...).
inline const char* to_string(ErrorCode c) noexcept {
  switch (c) {
    case ErrorCode::invalid_argument:
      return "invalid_argument";
    case ErrorCode::invalid_mesh:
      return "invalid_mesh";
    case ErrorCode::invalid_skeleton:
      return "invalid_skeleton";
    case ErrorCode::parse_error:
      return "parse_error";
    case ErrorCode::io_error:
      return "io_error";
    case ErrorCode::solver_failure:
      return "solver_failure";
    case ErrorCode::embedding_failed:
      return "embedding_failed";
    case ErrorCode::unsupported:
      return "unsupported";
  }
  return "unknown";
}

/// @brief The exception thrown by every chibi function.
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  /// @brief The stable category of this error.
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

/// @brief Invalid user input: argument, mesh or skeleton.
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// @brief A linear solve failed or produced non-finite values.
class SolverError : public Error {
 public:
  explicit SolverError(const std::string& message) : Error(ErrorCode::solver_failure, message) {}
};

namespace detail {

/// @brief Concatenates its arguments with operator<< into a string.
template <class... Args>
std::string cat(Args&&... args) {
  std::ostringstream os;
  os.precision(10);
  (os << ... << std::forward<Args>(args));
  return os.str();
}

}  // namespace detail

/// @brief Throws InvalidInput (for input codes), SolverError (solver_failure) or Error, with the
/// message `chibi::<where>: <message parts>`. For adapters, terms and tools that report errors
/// the way chibi does.
template <class... Args>
[[noreturn]] void fail(ErrorCode code, const char* where, Args&&... args) {
  std::string msg = detail::cat("chibi::", where, ": ", std::forward<Args>(args)...);
  if (code == ErrorCode::invalid_argument || code == ErrorCode::invalid_mesh || code == ErrorCode::invalid_skeleton)
    throw InvalidInput(code, msg);
  if (code == ErrorCode::solver_failure) throw SolverError(msg);
  throw Error(code, msg);
}

namespace detail {
using chibi::fail;
}  // namespace detail

}  // namespace chibi
