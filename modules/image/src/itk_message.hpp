// Turning ITK exceptions into volmesh::Error text (private to the image module, for its ITK sources only).
#pragma once

#include <itkMacro.h>

#include <string>

namespace volmesh::detail {

// ITK's description in one line, without its "itk::ERROR: Class(0x55d0...): " prefix (a pointer, so not
// reproducible). For NRRD only teem's innermost message, the one that says what is wrong.
std::string itk_message(const itk::ExceptionObject& e);

}  // namespace volmesh::detail
