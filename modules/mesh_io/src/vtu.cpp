// VTK XML unstructured grids (.vtu), through VTK: the only translation unit of volmesh that includes VTK.
// VTK does not throw: it reports through ErrorEvent/WarningEvent observers (or, with none attached, prints to
// vtkOutputWindow) and through return values and error codes. Every VTK object used here gets an observer that
// collects those messages, so nothing reaches the terminal and each failure becomes one volmesh::Error.
#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <cstdlib>
#include <iterator>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "formats.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/quality.hpp"

namespace volmesh::detail {

namespace fs = std::filesystem;

namespace {

// Collects the errors (and warnings, which VTK's XML reader uses for some malformed input) objects report.
class MessageCollector : public vtkCommand {
 public:
  static MessageCollector* New() { return new MessageCollector; }

  void Execute(vtkObject* caller, unsigned long event, void* call_data) override {
    std::string text = call_data ? static_cast<const char*>(call_data) : "unknown VTK error";
    // VTK prefixes "ClassName (0x55d0...): ", which names VTK's internals and changes from run to run.
    const std::size_t prefix = text.find("): ");
    if (prefix != std::string::npos && text.find(" (0x") < prefix) text.erase(0, prefix + 3);
    // The executive only says that the algorithm failed, with a dump of the request: the last resort.
    if (caller && caller->IsA("vtkExecutive"))
      pipeline.push_back(one_line(text));
    else
      (event == vtkCommand::ErrorEvent ? errors : warnings).push_back(one_line(text));
  }

  // The algorithm and its executive, which reports a failed pipeline request on its own.
  void watch(vtkAlgorithm* algorithm) {
    for (vtkObject* object : {static_cast<vtkObject*>(algorithm), static_cast<vtkObject*>(algorithm->GetExecutive())}) {
      object->AddObserver(vtkCommand::ErrorEvent, this);
      object->AddObserver(vtkCommand::WarningEvent, this);
    }
  }

  bool any() const { return !errors.empty() || !warnings.empty() || !pipeline.empty(); }

  // The most telling message: the first error of the reader, writer or parser itself.
  std::string first() const {
    for (const auto* list : {&errors, &warnings, &pipeline})
      if (!list->empty()) return list->front();
    return "unknown VTK error";
  }

  std::vector<std::string> errors;
  std::vector<std::string> warnings;
  std::vector<std::string> pipeline;
};

// The 3D Slicer convention: field data SPACE = "LPS" says the coordinates are LPS, so it does not flip them.
void add_space_lps(vtkUnstructuredGrid* grid) {
  vtkNew<vtkStringArray> space;
  space->SetName("SPACE");
  space->InsertNextValue("LPS");
  grid->GetFieldData()->AddArray(space);
}

vtkSmartPointer<vtkPoints> make_points(const TetMesh& mesh) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  // Double precision, so a write and read back returns the very same coordinates.
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.points.size()));
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const Vec3& p = mesh.points[i];
    points->SetPoint(static_cast<vtkIdType>(i), p.x, p.y, p.z);
  }
  return points;
}

// Cells of one type with `N` vertices each, from their vertex lists.
template <std::size_t N, typename Element>
vtkSmartPointer<vtkCellArray> make_cells(const std::vector<Element>& elements) {
  vtkNew<vtkIdTypeArray> offsets, connectivity;
  offsets->SetNumberOfValues(static_cast<vtkIdType>(elements.size() + 1));
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(elements.size() * N));
  vtkIdType k = 0;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    offsets->SetValue(static_cast<vtkIdType>(e), k);
    for (VertexId v : elements[e].v) connectivity->SetValue(k++, static_cast<vtkIdType>(v));
  }
  offsets->SetValue(static_cast<vtkIdType>(elements.size()), k);
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  cells->SetData(offsets, connectivity);
  return cells;
}

// VTK's error codes are errno values below FirstVTKErrorCode (the writers store the system error) and its own
// codes above; vtkErrorCode's names for those live in a VTK library this module does not link (CommonMisc).
std::string describe(unsigned long code) {
  if (code < vtkErrorCode::FirstVTKErrorCode) return std::strerror(static_cast<int>(code));
  switch (code) {
    case vtkErrorCode::FileNotFoundError: return "file not found";
    case vtkErrorCode::CannotOpenFileError: return "cannot open file";
    case vtkErrorCode::UnrecognizedFileTypeError: return "unrecognized file type";
    case vtkErrorCode::PrematureEndOfFileError: return "premature end of file";
    case vtkErrorCode::FileFormatError: return "file format error";
    case vtkErrorCode::NoFileNameError: return "no file name";
    case vtkErrorCode::OutOfDiskSpaceError: return "out of disk space";
    default: return "VTK error code " + std::to_string(code);
  }
}

// Runs a configured VTK writer on `grid` into `file`; throws CannotCreateOutput naming `target` and the
// format if VTK reports a failure (the error code, where set, says it without naming the temporary file
// VTK was given).
template <class Writer>
void run_writer(Writer* writer, vtkUnstructuredGrid* grid, const fs::path& file, const std::string& target, const char* format) {
  vtkNew<MessageCollector> messages;
  messages->watch(writer);
  writer->SetFileName(file.c_str());
  writer->SetInputData(grid);
  const int written = writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (written == 1 && code == vtkErrorCode::NoError && messages->errors.empty() && messages->pipeline.empty()) return;
  const std::string why = code != vtkErrorCode::NoError ? describe(code) : messages->first();
  throw Error(ErrorCode::CannotCreateOutput, target + ": cannot write " + format + " file: " + why);
}

void write_grid(vtkUnstructuredGrid* grid, const fs::path& file, const std::string& target) {
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  // Raw binary appended data, zlib-compressed, with 64-bit block headers so arrays beyond 4 GiB still work.
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetHeaderTypeToUInt64();
  run_writer(writer.Get(), grid, file, target, "VTU");
}

// The labels of the cells: "Label" as this writer names them, else the names other tools write ("MaterialIds":
// OpenGeoSys and ParaView; "gmsh:physical": meshio converting a .msh; "CellEntityIds": Gmsh's own VTU export).
vtkDataArray* label_array(vtkUnstructuredGrid* grid) {
  for (const char* name : {"Label", "MaterialIds", "gmsh:physical", "CellEntityIds"})
    if (vtkDataArray* array = grid->GetCellData()->GetArray(name)) return array;
  return nullptr;
}

// The tets with cell data Label and MinDihedral and field data SPACE = LPS: the grid of both VTK formats.
vtkSmartPointer<vtkUnstructuredGrid> tet_grid(const TetMesh& mesh, vtkPoints* points) {
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid->SetPoints(points);
  grid->SetCells(VTK_TETRA, make_cells<4>(mesh.tets));
  vtkNew<vtkIntArray> labels;
  labels->SetName("Label");
  labels->SetNumberOfValues(static_cast<vtkIdType>(mesh.tets.size()));
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) labels->SetValue(static_cast<vtkIdType>(t), mesh.tets[t].label);
  grid->GetCellData()->AddArray(labels);
  const std::vector<double> angles = min_dihedral_per_tet(mesh);
  vtkNew<vtkDoubleArray> min_dihedral;
  min_dihedral->SetName("MinDihedral");
  min_dihedral->SetNumberOfValues(static_cast<vtkIdType>(angles.size()));
  for (std::size_t t = 0; t < angles.size(); ++t) min_dihedral->SetValue(static_cast<vtkIdType>(t), angles[t]);
  grid->GetCellData()->AddArray(min_dihedral);
  add_space_lps(grid);
  return grid;
}

void write_legacy_grid(vtkUnstructuredGrid* grid, const fs::path& file, const std::string& target) {
  vtkNew<vtkUnstructuredGridWriter> writer;
  writer->SetFileTypeToBinary();
  run_writer(writer.Get(), grid, file, target, "VTK");
}

}  // namespace

void write_vtk_legacy(const TetMesh& mesh, const fs::path& file, const std::string& target) {
  const vtkSmartPointer<vtkPoints> points = make_points(mesh);
  write_legacy_grid(tet_grid(mesh, points), file, target);
}

void write_vtu(const TetMesh& mesh, const fs::path& file, const fs::path& faces_file, const std::string& target) {
  const vtkSmartPointer<vtkPoints> points = make_points(mesh);
  const vtkSmartPointer<vtkUnstructuredGrid> grid = tet_grid(mesh, points);

  // The faces share the mesh's point list, so vertex ids mean the same in both files.
  vtkNew<vtkUnstructuredGrid> faces;
  faces->SetPoints(points);
  faces->SetCells(VTK_TRIANGLE, make_cells<3>(mesh.faces));
  vtkNew<vtkIntArray> pairs, inside;
  pairs->SetName("LabelPair");
  pairs->SetNumberOfComponents(2);
  pairs->SetComponentName(0, "inside");
  pairs->SetComponentName(1, "outside");
  pairs->SetNumberOfTuples(static_cast<vtkIdType>(mesh.faces.size()));
  inside->SetName("Label");
  inside->SetNumberOfValues(static_cast<vtkIdType>(mesh.faces.size()));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto id = static_cast<vtkIdType>(f);
    pairs->SetTypedComponent(id, 0, mesh.faces[f].inside);
    pairs->SetTypedComponent(id, 1, mesh.faces[f].outside);
    inside->SetValue(id, mesh.faces[f].inside);
  }
  faces->GetCellData()->AddArray(pairs);
  faces->GetCellData()->AddArray(inside);
  add_space_lps(faces);

  write_grid(grid, file, target);
  fs::path faces_target = target;
  faces_target.replace_extension(".faces.vtu");
  write_grid(faces, faces_file, faces_target.string());
}

// VTK sizes its buffers from the block headers of appended data before reading the blocks: an 8 KB file
// whose header claims 2^32 compressed blocks made it allocate and fill 32 GB (found by the vtu fuzz target).
// Every appended array's header is checked here against the bytes the appended section holds: with a
// compressor, [number of blocks, block size, last block size, compressed size of each block] must fit and
// the compressed blocks with them; without, the byte count the array starts with. Inline arrays are small
// in VTK's own files and are left to VTK.
void check_appended_data(const fs::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::size_t appended = text.find("<AppendedData");
  if (appended == std::string::npos) return;
  const std::size_t marker = text.find('_', text.find('>', appended));
  const std::size_t close = text.rfind("</AppendedData>");
  if (marker == std::string::npos || close == std::string::npos || close < marker)
    throw Error(ErrorCode::BadData, name + ": the appended data has no '_' start or no end");
  const std::size_t start = marker + 1, end = close;
  const std::string head = text.substr(0, appended);
  const auto attribute = [](const std::string& element, const char* key) -> std::string {
    const std::string needle = std::string(" ") + key + "=\"";
    const std::size_t at = element.find(needle);
    if (at == std::string::npos) return {};
    const std::size_t value = at + needle.size();
    return element.substr(value, element.find('"', value) - value);
  };
  const std::size_t file_tag = head.find("<VTKFile");
  const std::string vtk_file = file_tag == std::string::npos ? std::string() : head.substr(file_tag, head.find('>', file_tag) - file_tag);
  if (attribute(vtk_file, "byte_order") == "BigEndian") return;  // not what volmesh or VTK on this machine write
  const std::size_t word = attribute(vtk_file, "header_type") == "UInt64" ? 8 : 4;
  const bool compressed = !attribute(vtk_file, "compressor").empty();
  const auto read_word = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (std::size_t b = 0; b < word; ++b) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(text[at + b])) << (8 * b);
    return v;
  };
  // Every element with format="appended": DataArray, and the Array of field data.
  for (std::size_t found = head.find("format=\"appended\""); found != std::string::npos; found = head.find("format=\"appended\"", found + 1)) {
    const std::size_t element = head.rfind('<', found), stop = head.find('>', found);
    const std::string tag = head.substr(element, stop == std::string::npos ? std::string::npos : stop - element);
    const std::string offset_text = attribute(tag, "offset");
    char* offset_end = nullptr;
    const unsigned long long offset = std::strtoull(offset_text.c_str(), &offset_end, 10);
    const std::string array = name + ": appended array \"" + attribute(tag, "Name") + "\"";
    if (offset_text.empty() || *offset_end != '\0' || offset >= end - start) throw Error(ErrorCode::BadData, array + ": offset " + offset_text + " is outside the appended data");
    const std::size_t at = start + offset, left = end - at;
    if (!compressed) {
      if (left < word || read_word(at) > left - word) throw Error(ErrorCode::BadData, array + ": claims more bytes than the file holds");
      continue;
    }
    if (left < 3 * word) throw Error(ErrorCode::BadData, array + ": its block header is cut");
    const std::uint64_t blocks = read_word(at), block_size = read_word(at + word), last_size = read_word(at + 2 * word);
    if (blocks > (left - 3 * word) / word) throw Error(ErrorCode::BadData, array + ": claims " + std::to_string(blocks) + " compressed blocks, more than the file holds");
    // VTK divides by the block size (a 0 stopped it with SIGFPE, found by the vtu fuzz target).
    if (blocks > 0 && (block_size == 0 || last_size > block_size))
      throw Error(ErrorCode::BadData, array + ": block sizes " + std::to_string(block_size) + " and " + std::to_string(last_size) + " (last) are not a compressed array's");
    std::uint64_t room = left - (3 + blocks) * word;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const std::uint64_t size = read_word(at + (3 + b) * word);
      if (size > room) throw Error(ErrorCode::BadData, array + ": its compressed blocks are longer than the file");
      room -= size;
    }
  }
}

TetMesh read_vtu(const fs::path& path) {
  const std::string name = path.string();
  check_appended_data(path);
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  vtkNew<MessageCollector> messages;
  messages->watch(reader);
  // The XML parser and the per-piece readers are made during Update(); the reader hands them these observers.
  reader->SetParserErrorObserver(messages);
  reader->SetReaderErrorObserver(messages);
  if (!reader->CanReadFile(path.c_str()))
    throw Error(ErrorCode::BadData, name + ": not a VTK XML UnstructuredGrid file");
  reader->SetFileName(path.c_str());
  try {
    reader->Update();
  } catch (const std::exception& e) {
    // VTK sizes its buffers from the file's block headers; corrupt ones make it throw length_error or bad_alloc.
    throw Error(ErrorCode::BadData, name + ": corrupt data (" + e.what() + ")");
  }
  // A truncated or corrupt file can still yield a partial grid: any error or warning means it is not usable.
  if (messages->any()) throw Error(ErrorCode::BadData, name + ": " + messages->first());
  if (reader->GetErrorCode() != vtkErrorCode::NoError)
    throw Error(ErrorCode::BadData, name + ": " + describe(reader->GetErrorCode()));
  vtkUnstructuredGrid* grid = reader->GetOutput();

  TetMesh mesh;
  const vtkIdType n_points = grid->GetNumberOfPoints();
  if (static_cast<std::uint64_t>(n_points) > std::numeric_limits<VertexId>::max())
    throw Error(ErrorCode::BadData, name + ": " + std::to_string(n_points) + " points, more than volmesh can index");
  mesh.points.resize(static_cast<std::size_t>(n_points));
  for (vtkIdType i = 0; i < n_points; ++i) {
    double p[3];
    grid->GetPoint(i, p);
    mesh.points[static_cast<std::size_t>(i)] = {p[0], p[1], p[2]};
  }

  const vtkIdType n_cells = grid->GetNumberOfCells();
  vtkDataArray* labels = label_array(grid);
  if (labels && labels->GetNumberOfTuples() != n_cells)
    throw Error(ErrorCode::BadData, name + ": cell array " + labels->GetName() + " has " +
                                        std::to_string(labels->GetNumberOfTuples()) + " values for " +
                                        std::to_string(n_cells) + " cells");
  for (vtkIdType c = 0; c < n_cells; ++c) {
    if (grid->GetCellType(c) != VTK_TETRA) continue;
    vtkIdType count = 0;
    const vtkIdType* ids = nullptr;
    grid->GetCellPoints(c, count, ids);
    if (count != 4)
      throw Error(ErrorCode::BadData,
                  name + ": cell " + std::to_string(c) + " is a tetrahedron with " + std::to_string(count) + " points");
    Tet tet;
    for (int k = 0; k < 4; ++k) {
      if (ids[k] < 0 || ids[k] >= n_points)
        throw Error(ErrorCode::BadData, name + ": cell " + std::to_string(c) + " names point " +
                                            std::to_string(ids[k]) + " of " + std::to_string(n_points));
      tet.v[static_cast<std::size_t>(k)] = static_cast<VertexId>(ids[k]);
    }
    // A file without labels is one tissue.
    tet.label = 1;
    if (labels) {
      const double value = labels->GetComponent(c, 0);
      if (!(std::trunc(value) == value && value >= std::numeric_limits<MeshLabel>::min() &&
            value <= std::numeric_limits<MeshLabel>::max()))
        throw Error(ErrorCode::BadData, name + ": cell " + std::to_string(c) + " has label " + std::to_string(value) +
                                            " in " + labels->GetName() + ", not a 32-bit integer");
      tet.label = static_cast<MeshLabel>(value);
    }
    mesh.tets.push_back(tet);
  }
  if (mesh.tets.empty())
    throw Error(ErrorCode::BadData, name + ": no tetrahedra among its " + std::to_string(n_cells) + " cells");
  mesh.faces = derive_faces(mesh);
  return mesh;
}

}  // namespace volmesh::detail
