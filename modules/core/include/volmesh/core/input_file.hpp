// Inputs that only look like files. A FIFO, a socket or a device blocks the reader that opens it (a FIFO
// with no writer: forever, and no --timeout can help before a case has started) or streams without end,
// so every reader entry refuses them by what stat() says, before anything opens them.
#pragma once

#include <filesystem>

namespace volmesh {

// Throws Error(NoInput) naming the file unless `path` is a regular file or a folder (symbolic links
// followed: a link to a regular file is fine). For a folder (a DICOM series), the same for each entry
// directly in it, which is what the folder readers open. A path that does not exist passes: each reader
// says "no such file" its own way.
void check_input_file(const std::filesystem::path& path);

}  // namespace volmesh
