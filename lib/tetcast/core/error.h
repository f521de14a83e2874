#pragma once
/// @file error.h
/// @brief The typed exceptions thrown by the tetcast library.
///
/// Every message names the file, the element and the problem, so a tool can print
/// `what()` as its one-line error.
#include <sstream>
#include <stdexcept>
#include <string>

namespace tetcast {

/// Base of all tetcast errors.
class Error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};
/// A file could not be read or written, or its contents are malformed.
class IoError : public Error {
  public:
    using Error::Error;
};
/// An argument, a scene key or a mesh element is invalid.
class ValueError : public Error {
  public:
    using Error::Error;
};
/// A conversion (surface or volume to tets) failed.
class ConversionError : public Error {
  public:
    using Error::Error;
};
/// A long operation was interrupted by the user.
class InterruptedError : public Error {
  public:
    using Error::Error;
};

namespace detail {
template <typename... Args>
std::string concat(Args&&... args) {
    std::ostringstream os;
    (os << ... << args);
    return os.str();
}
}  // namespace detail

/// Throws `E` with the streamed arguments as its message: `fail<IoError>(path, ": bad", n)`.
template <typename E, typename... Args>
[[noreturn]] void fail(Args&&... args) {
    throw E(detail::concat(std::forward<Args>(args)...));
}

}  // namespace tetcast
