#include "tcal/error.hpp"

#include <utility>

namespace tcal {
namespace {
std::string located(const std::string& file, std::size_t line, std::size_t column,
                    const std::string& message) {
  // Built with append() alone: GCC 12 warns falsely (-Wrestrict) on
  // chains of operator+ with std::to_string.
  std::string s = file;
  if (line > 0) s.append(":").append(std::to_string(line));
  if (line > 0 && column > 0) s.append(":").append(std::to_string(column));
  if (!s.empty()) s.append(": ");
  s.append(message);
  return s;
}
}  // namespace

InputError::InputError(std::string file, std::size_t line, std::size_t column,
                       const std::string& message)
    : Error(located(file, line, column, message)),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

InputError::InputError(const std::string& message) : Error(message) {}

}  // namespace tcal
