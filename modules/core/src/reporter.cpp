#include "volmesh/core/reporter.hpp"

#include <string>

#include "volmesh/core/error.hpp"

namespace volmesh {

void Reporter::log(LogLevel, std::string_view) {}

void Reporter::progress(std::string_view, double, std::string_view) {}

bool Reporter::cancel_requested() const { return false; }

void Reporter::throw_if_cancelled(std::string_view stage) const {
  if (cancel_requested()) throw Error(ErrorCode::Cancelled, "cancelled during " + std::string(stage));
}

Reporter& null_reporter() {
  static Reporter reporter;
  return reporter;
}

}  // namespace volmesh
