// A DICOM file's element lengths against its size, before GDCM parses it (private to the image module).
#pragma once

#include <string>

namespace volmesh::detail {

// GDCM allocates (and zero-fills) the length an element announces before it finds the file too short, so
// a damaged 3 KB slice claiming 4 GB takes 4 GB, and it aborts on some damage (a failed assertion). This
// walks the elements of a file that starts like DICOM (the "DICM" preamble, or a dataset starting at group
// 0002 or 0008 in little endian) through the nesting of sequences and items, and throws Error(BadData)
// naming the file, the element and its offset when a length exceeds the bytes left or a VR is unknown.
// Returns false for any other file: not DICOM to volmesh, and not given to GDCM (which guessed at such files
// and allocated 3.5 GB for one of 97 bytes). Deflated datasets are checked up to their file meta
// information only.
bool check_dicom_lengths(const std::string& file);

}  // namespace volmesh::detail
