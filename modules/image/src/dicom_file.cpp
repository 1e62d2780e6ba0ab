#include "dicom_file.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace {

constexpr std::uint32_t kUndefined = 0xffffffff;
constexpr int kMaxDepth = 64;  // sequences in sequences: deeper is no real object, and would exhaust the stack

struct Walker {
  const std::string& file;
  const std::vector<unsigned char>& bytes;
  bool big_endian = false;

  std::uint32_t u16(std::size_t at) const {
    return big_endian ? (bytes[at] << 8 | bytes[at + 1]) : (bytes[at] | bytes[at + 1] << 8);
  }
  std::uint32_t u32(std::size_t at) const {
    return big_endian ? (std::uint32_t{bytes[at]} << 24 | bytes[at + 1] << 16 | bytes[at + 2] << 8 | bytes[at + 3])
                      : (bytes[at] | bytes[at + 1] << 8 | bytes[at + 2] << 16 | std::uint32_t{bytes[at + 3]} << 24);
  }

  [[noreturn]] void damaged(std::uint32_t group, std::uint32_t element, std::size_t at, const std::string& problem) const {
    // (0000,0000) stands for an element whose tag could not be read.
    char tag[64];
    if (group == 0 && element == 0) std::snprintf(tag, sizeof tag, "the element at byte %zu", at);
    else std::snprintf(tag, sizeof tag, "element (%04x,%04x) at byte %zu", group, element, at);
    throw Error(ErrorCode::BadData, file + ": damaged DICOM file: " + tag + " " + problem);
  }

  // The VRs whose length takes 4 bytes after 2 reserved ones in explicit VR encodings (PS3.5 7.1.2).
  static bool long_vr(const unsigned char* vr) {
    static constexpr std::string_view kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
    for (const std::string_view v : kLong)
      if (vr[0] == v[0] && vr[1] == v[1]) return true;
    return false;
  }

  // GDCM stops the process (a failed assertion) on a VR it does not know in the file meta information:
  // every explicit VR must be one of DICOM's (PS3.5 6.2).
  static bool known_vr(const unsigned char* vr) {
    static constexpr std::string_view kKnown[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV",
                                                  "OW", "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    for (const std::string_view v : kKnown)
      if (vr[0] == v[0] && vr[1] == v[1]) return true;
    return false;
  }

  // Walks elements from `at` until `end`, or until a delimiter when `until_delimiter`; returns the position
  // after the last element (after the delimiter). `meta_only`: stop before the first element of another
  // group than 0002 (the end of the file meta information).
  std::size_t walk(std::size_t at, std::size_t end, bool explicit_vr, bool until_delimiter, int depth, bool meta_only = false) const {
    if (depth > kMaxDepth) damaged(0, 0, at, "nests sequences more than 64 deep");
    while (at < end) {
      if (end - at < 8) damaged(0, 0, at, "is cut: the file ends inside its header");
      const std::uint32_t group = u16(at), element = u16(at + 2);
      if (meta_only && group != 0x0002) return at;
      if (group == 0xfffe) {  // items and delimiters: tag and a 4-byte length in every encoding
        const std::uint32_t length = u32(at + 4);
        at += 8;
        if (element == 0xe00d || element == 0xe0dd) {
          if (until_delimiter) return at;
          continue;  // a stray delimiter: GDCM skips it
        }
        if (length == kUndefined) {
          at = walk(at, end, explicit_vr, true, depth + 1);
        } else {
          if (length > end - at) damaged(group, element, at - 8, "claims " + std::to_string(length) + " bytes, " + std::to_string(end - at) + " remain");
          at += length;
        }
        continue;
      }
      std::size_t header = 8;
      std::uint32_t length = 0;
      bool sequence = false;
      if (explicit_vr) {
        const unsigned char* vr = bytes.data() + at + 4;
        if (!known_vr(vr)) {
          char text[40];
          std::snprintf(text, sizeof text, "has no valid VR (bytes %02x %02x)", vr[0], vr[1]);
          damaged(group, element, at, text);
        }
        if (long_vr(vr)) {
          if (end - at < 12) damaged(group, element, at, "is cut: the file ends inside its header");
          header = 12;
          length = u32(at + 8);
        } else {
          length = u16(at + 6);
        }
        sequence = vr[0] == 'S' && vr[1] == 'Q';
      } else {
        length = u32(at + 4);
      }
      at += header;
      if (length == kUndefined) {
        // A sequence, encapsulated pixel data or UN of undefined length: items up to the delimiter. Inside UN
        // (and implicit files) the encoding is implicit VR.
        at = walk(at, end, explicit_vr && sequence, true, depth + 1);
        continue;
      }
      if (length > end - at) damaged(group, element, at - header, "claims " + std::to_string(length) + " bytes, " + std::to_string(end - at) + " remain");
      at += length;
    }
    if (until_delimiter) damaged(0, 0, end, "is cut: the file ends inside a sequence of undefined length");
    return at;
  }
};

}  // namespace

bool check_dicom_lengths(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return true;  // GDCM says what it cannot open
  const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  Walker w{file, bytes};
  std::size_t at = 0;
  if (bytes.size() >= 132 && std::memcmp(bytes.data() + 128, "DICM", 4) == 0) {
    at = 132;
    // GDCM fails an assertion on a file that ends after its preamble (found by the dicom fuzz target: 132
    // bytes, "DICM" last).
    if (bytes.size() - at < 8) w.damaged(0, 0, at, "is missing: the file ends within 8 bytes of its DICM preamble");
  } else if (bytes.size() < 2 || !((bytes[0] == 0x02 || bytes[0] == 0x08) && bytes[1] == 0x00)) {
    return false;
  }
  const auto explicit_at = [&](std::size_t p) { return p + 6 <= bytes.size() && bytes[p + 4] >= 'A' && bytes[p + 4] <= 'Z' && bytes[p + 5] >= 'A' && bytes[p + 5] <= 'Z'; };
  // The file meta information (group 0002) is explicit VR little endian and names the dataset's encoding.
  std::string syntax;
  if (at + 4 <= bytes.size() && w.u16(at) == 0x0002) {
    const std::size_t meta_start = at;
    at = w.walk(at, bytes.size(), true, false, 0, true);
    for (std::size_t p = meta_start; p + 8 <= at;) {
      const std::uint32_t element = w.u16(p + 2);
      const bool long_form = Walker::long_vr(bytes.data() + p + 4);
      const std::size_t header = long_form ? 12 : 8;
      const std::uint32_t length = long_form ? w.u32(p + 8) : w.u16(p + 6);
      if (element == 0x0010) syntax.assign(reinterpret_cast<const char*>(bytes.data() + p + header), length);
      p += header + length;
    }
    while (!syntax.empty() && (syntax.back() == '\0' || syntax.back() == ' ')) syntax.pop_back();
    // GDCM fails an assertion on a file that ends with its meta information, or whose meta information
    // names no transfer syntax (found by the dicom fuzz target: a slice cut after (0002,0002)).
    if (at >= bytes.size()) w.damaged(0x0002, 0x0000, meta_start, "(the file meta information) ends the file: there is no dataset");
    if (syntax.empty()) w.damaged(0x0002, 0x0010, meta_start, "(TransferSyntaxUID) is missing from the file meta information");
  }
  if (syntax == "1.2.840.10008.1.2.1.99") return true;  // deflated: the dataset is a zlib stream
  w.big_endian = syntax == "1.2.840.10008.1.2.2";
  const bool explicit_vr = syntax.empty() ? explicit_at(at) : syntax != "1.2.840.10008.1.2";
  w.walk(at, bytes.size(), explicit_vr, false, 0);
  return true;
}

}  // namespace volmesh::detail
