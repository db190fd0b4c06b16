#pragma once
/// @file errors.hpp
/// @brief The exception types of vgc: every bad input names where it came from and which field.

#include <sstream>
#include <stdexcept>
#include <string>

namespace vgc {

/// @brief Bad input: a malformed or inconsistent file, argument or array.
class InvalidInput : public std::invalid_argument {
 public:
  /// @brief `source` is the file or argument, `field` the element within it, `problem` what is wrong.
  InvalidInput(std::string source, std::string field, const std::string& problem)
      : std::invalid_argument(source + ": " + field + ": " + problem),
        source_(std::move(source)),
        field_(std::move(field)) {}

  /// @brief The file or argument the bad value came from.
  const std::string& source() const { return source_; }
  /// @brief The field (element, key or argument name) that holds the bad value.
  const std::string& field() const { return field_; }

 private:
  std::string source_;
  std::string field_;
};

/// @brief A number as error messages print it: shortest form, e.g. "0.1", "1e+300", "nan".
inline std::string numberText(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

}  // namespace vgc
