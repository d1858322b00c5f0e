#include "ilgm/core/error.hpp"

#include <sstream>

namespace ilgm {

std::string SourceLocation::prefix() const {
  std::ostringstream out;
  if (!file.empty()) {
    out << file;
    if (line > 0) out << ':' << line;
    out << ": ";
  } else if (line > 0) {
    out << "line " << line << ": ";
  }
  if (!key.empty()) out << "key '" << key << "': ";
  return out.str();
}

InputError::InputError(const SourceLocation& where, const std::string& message)
    : std::runtime_error(where.prefix() + message), where_(where) {}

void demand_failed(const char* condition, const char* file, int line, const std::string& message) {
  std::ostringstream out;
  out << "internal error at " << file << ':' << line << ": " << message << " (failed: " << condition
      << ")";
  throw InternalError(out.str());
}

}  // namespace ilgm
