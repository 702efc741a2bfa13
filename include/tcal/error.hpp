#pragma once
/// @file error.hpp
/// Exceptions. Bad input (files, flags, models) throws InputError, which the
/// command line turns into exit status 2; everything tcal throws derives from
/// tcal::Error, itself a std::runtime_error. Non-convergence is reported by
/// status values, not exceptions.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace tcal {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input. `what()` reads "FILE:LINE:COLUMN: message" (line and column
/// are 1-based and left out when 0, i.e. unknown).
class InputError : public Error {
 public:
  InputError(std::string file, std::size_t line, std::size_t column, const std::string& message);
  explicit InputError(const std::string& message);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }

 private:
  std::string file_;
  std::size_t line_ = 0;
  std::size_t column_ = 0;
};

/// A model that cannot be used: a matrix that is not a rotation, a fit whose
/// geometry determines nothing.
class ModelError : public Error {
 public:
  using Error::Error;
};

}  // namespace tcal
