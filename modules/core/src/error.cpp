#include "volmesh/core/error.hpp"

#include <utility>

namespace volmesh {

int exit_status(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::InvalidArgument: return 64;
    case ErrorCode::BadData: return 65;
    case ErrorCode::NoInput: return 66;
    case ErrorCode::Internal: return 70;
    case ErrorCode::CannotCreateOutput: return 73;
    case ErrorCode::Temporary: return 75;
    case ErrorCode::Cancelled: return 130;
  }
  return 70;
}

std::string_view to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::InvalidArgument: return "invalid-argument";
    case ErrorCode::BadData: return "bad-data";
    case ErrorCode::NoInput: return "no-input";
    case ErrorCode::Internal: return "internal";
    case ErrorCode::CannotCreateOutput: return "cannot-create-output";
    case ErrorCode::Temporary: return "temporary";
    case ErrorCode::Cancelled: return "cancelled";
  }
  return "internal";
}

std::string one_line(std::string_view text) {
  std::string out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    const auto first = line.find_first_not_of(" \t\r");
    const auto last = line.find_last_not_of(" \t\r");
    if (first != std::string_view::npos) {
      if (!out.empty()) out += "; ";
      out += line.substr(first, last - first + 1);
    }
    start = end + 1;
  }
  return out;
}

std::string printable_excerpt(std::string_view bytes, std::size_t max_bytes) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < bytes.size() && i < max_bytes; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (bytes.size() > max_bytes) out += "...";
  return out;
}

Error::Error(ErrorCode code, const std::string& message) : std::runtime_error(one_line(message)), code_(code) {}

Error::Error(ErrorCode code, std::string parameter, const std::string& problem)
    : std::runtime_error(one_line(parameter + " " + problem)), code_(code), parameter_(std::move(parameter)), problem_(one_line(problem)) {}

std::string Error::message_naming(std::string_view name) const {
  return parameter_.empty() ? std::string(what()) : std::string(name) + " " + problem_;
}

Error Error::renamed(std::string parameter) const { return parameter_.empty() ? *this : Error(code_, std::move(parameter), problem_); }

}  // namespace volmesh
