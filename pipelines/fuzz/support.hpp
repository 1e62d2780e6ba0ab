// The fuzz targets (issue 15): each takes one input, as a file would hold it, and hands it to one reader.
// A reader may refuse the input with volmesh::Error (that is the point of its checks); anything else (a
// crash, another exception, a sanitizer report, a hang, memory beyond the fuzzer's limit) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace volmesh::fuzz {

using Target = void (*)(const std::uint8_t* data, std::size_t size);

// The target called `name` ("nrrd", "nifti", "metaimage", "inr", "dicom", "vdb", "msh", "vtu", "medit",
// "manifest", "tissues"), or nullptr.
Target target(std::string_view name);

// The names above, separated by spaces, for usage lines.
const char* target_names();

}  // namespace volmesh::fuzz
