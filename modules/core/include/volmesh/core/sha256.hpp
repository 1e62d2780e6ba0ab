// SHA-256 (FIPS 180-4) of bytes, files and folders: reports and batch runs name their input by content, so
// a rerun can tell whether a case's input changed.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace volmesh {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  std::string hex();  // finishes; the object is then spent

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;
};

std::string sha256_hex(std::string_view bytes);

// A file's digest; for a folder (a DICOM series), the digest of every regular file below it in path order,
// each as its relative path, a NUL byte and its content digest. Throws Error(NoInput) if unreadable, or if
// it is a FIFO or a device, or a folder holding one (check_input_file), which reading would block on.
std::string sha256_of_path(const std::filesystem::path& path);

}  // namespace volmesh
