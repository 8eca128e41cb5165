#pragma once
// Result<T>: an expected value or an Error naming what went wrong and where. The standard
// std::expected is C++23; this is the small subset the project needs in C++20.

#include <string>
#include <utility>
#include <variant>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

// A user-facing failure: `message` says what was wrong, where, and what is accepted.
struct Error {
  std::string message;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value)
      : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error)
      : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    ECHOSLICE_ASSERT(ok(), "Result::value() on an error");
    return std::get<0>(state_);
  }
  const T& value() const& {
    ECHOSLICE_ASSERT(ok(), "Result::value() on an error");
    return std::get<0>(state_);
  }
  T&& value() && {
    ECHOSLICE_ASSERT(ok(), "Result::value() on an error");
    return std::get<0>(std::move(state_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    ECHOSLICE_ASSERT(!ok(), "Result::error() on a value");
    return std::get<1>(state_);
  }

 private:
  std::variant<T, Error> state_;
};

// For operations that produce nothing but may fail.
struct Success {};
using Status = Result<Success>;

}  // namespace echoslice::io
