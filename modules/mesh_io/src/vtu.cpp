// VTK XML unstructured grids (.vtu) and one tissue's surface as VTK XML PolyData (.vtp), through VTK: the
// only translation unit of volmesh that includes VTK.
// VTK does not throw: it reports through ErrorEvent/WarningEvent observers (or, with none attached, prints to
// vtkOutputWindow) and through return values and error codes. Every VTK object used here gets an observer that
// collects those messages, so nothing reaches the terminal and each failure becomes one volmesh::Error.
#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkIdTypeArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <array>
#include <cctype>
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

// Where 3D Slicer learns that a model's coordinates are LPS, so it does not flip them, as its
// vtkMRMLModelStorageNode::ReadDataInternal reads it (Libs/MRML/Core/vtkMRMLModelStorageNode.cxx, Slicer main
// 583e9b3): .vtu (line 290) and .vtp (line 271) from field data, GetCoordinateSystemFromFieldData, which takes
// only a vtkStringArray named SPACE (line 982) holding "LPS"; legacy .vtk (line 261) from the header line,
// GetCoordinateSystemFromFileHeader ("SPACE=LPS" anywhere in it, line 962). A file with neither gets the
// storage node's own coordinate system (lines 436-483): LPS for a file loaded on its own or a CLI module's
// output (the constructor's default, line 104, since Slicer 4.11; Slicer 4.10 and older read no SPACE at
// all and took every model as RAS), with a warning in the log; RAS for a model listed in a scene saved by
// Slicer 4.10 or older (lines 123-128, 470-472), or where a user chose RAS.
// meshio 5.0 reads no string array: its VTU reader refuses type "String" (meshio/vtu/_vtu.py line 533, and
// its raw appended-data parser asserts every block is a <DataArray>, line 245), so only the .vtp (which
// meshio does not read at all) and MeshFormat::VtuSlicer carry this field.
void add_space_lps(vtkDataObject* data) {
  vtkNew<vtkStringArray> space;
  space->SetName("SPACE");
  space->InsertNextValue("LPS");
  data->GetFieldData()->AddArray(space);
}

// Every node: the vertices, then an order-2 mesh's mid-edge nodes (point id = node id).
vtkSmartPointer<vtkPoints> make_points(const TetMesh& mesh) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  // Double precision, so a write and read back returns the very same coordinates.
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.node_count()));
  for (std::size_t i = 0; i < mesh.node_count(); ++i) {
    const Vec3 p = mesh.node(i);
    points->SetPoint(static_cast<vtkIdType>(i), p.x, p.y, p.z);
  }
  return points;
}

// `count` cells of `nodes_per_cell` nodes each, the first ones of nodes_of(cell): VTK's node order for the
// linear and the quadratic tetrahedron (types 10, 24) and triangle (5, 22) is volmesh's (kTetEdges, kFaceEdges,
// as vtkQuadraticTetra's documentation lists them: mid-edge nodes of (0,1), (1,2), (2,0), (0,3), (1,3), (2,3)).
template <typename Ids, typename NodesOf>
vtkSmartPointer<vtkCellArray> fill_cells(std::size_t count, int nodes_per_cell, NodesOf nodes_of) {
  using Id = typename Ids::ValueType;
  vtkNew<Ids> offsets, connectivity;
  offsets->SetNumberOfValues(static_cast<vtkIdType>(count + 1));
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(count * static_cast<std::size_t>(nodes_per_cell)));
  Id k = 0;
  for (std::size_t e = 0; e < count; ++e) {
    offsets->SetValue(static_cast<vtkIdType>(e), k);
    const auto nodes = nodes_of(e);
    for (int i = 0; i < nodes_per_cell; ++i) connectivity->SetValue(k++, static_cast<Id>(nodes[i]));
  }
  offsets->SetValue(static_cast<vtkIdType>(count), k);
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  cells->SetData(offsets, connectivity);
  return cells;
}

// 32-bit offsets and connectivity when every id fits, as VTK's own cell arrays store them by default: the
// writer stores them as they are, so there are half the bytes to compress (skull-S: 16.5 -> 15.7 MB, the
// write 0.58-0.67 -> 0.51-0.52 s in two runs each). Readers take either width.
template <typename NodesOf>
vtkSmartPointer<vtkCellArray> make_cells(std::size_t count, int nodes_per_cell, std::size_t node_count, NodesOf nodes_of) {
  constexpr std::size_t kInt32 = static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());
  if (count * static_cast<std::size_t>(nodes_per_cell) < kInt32 && node_count < kInt32) return fill_cells<vtkTypeInt32Array>(count, nodes_per_cell, nodes_of);
  return fill_cells<vtkTypeInt64Array>(count, nodes_per_cell, nodes_of);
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

// Runs a configured VTK writer on `data` into `file`; throws CannotCreateOutput naming `target` and the
// format if VTK reports a failure (the error code, where set, says it without naming the temporary file
// VTK was given).
template <class Writer>
void run_writer(Writer* writer, vtkDataObject* data, const fs::path& file, const std::string& target, const char* format) {
  vtkNew<MessageCollector> messages;
  messages->watch(writer);
  writer->SetFileName(file.c_str());
  writer->SetInputData(data);
  const int written = writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (written == 1 && code == vtkErrorCode::NoError && messages->errors.empty() && messages->pipeline.empty()) return;
  const std::string why = code != vtkErrorCode::NoError ? describe(code) : messages->first();
  throw Error(ErrorCode::CannotCreateOutput, target + ": cannot write " + format + " file: " + why);
}

// Raw binary appended data, zlib-compressed, with 64-bit block headers so arrays beyond 4 GiB still work.
// Level 1: on skull-S (687k tets) the files were 1.3-1.5% larger than at VTK's default level 5 and written
// in 0.55 s instead of 1.17 (10-node tets: 1.77 s instead of 3.33).
template <class Writer>
void set_appended_zlib(Writer* writer) {
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetCompressionLevel(1);
  writer->SetHeaderTypeToUInt64();
}

void write_grid(vtkUnstructuredGrid* grid, const fs::path& file, const std::string& target) {
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  set_appended_zlib(writer.Get());
  run_writer(writer.Get(), grid, file, target, "VTU");
}

// The labels of the cells: "Label" as this writer names them, else the names other tools write ("MaterialIds":
// OpenGeoSys and ParaView; "gmsh:physical": meshio converting a .msh; "CellEntityIds": Gmsh's own VTU export).
vtkDataArray* label_array(vtkUnstructuredGrid* grid) {
  for (const char* name : {"Label", "MaterialIds", "gmsh:physical", "CellEntityIds"})
    if (vtkDataArray* array = grid->GetCellData()->GetArray(name)) return array;
  return nullptr;
}

// The tets with cell data Label and MinDihedral: the grid of both VTK formats.
vtkSmartPointer<vtkUnstructuredGrid> tet_grid(const TetMesh& mesh, vtkPoints* points, int threads) {
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid->SetPoints(points);
  grid->SetCells(mesh.quadratic() ? VTK_QUADRATIC_TETRA : VTK_TETRA,
                 make_cells(mesh.tets.size(), mesh.quadratic() ? 10 : 4, mesh.node_count(), [&](std::size_t t) { return mesh.tet_nodes(t); }));
  vtkNew<vtkIntArray> labels;
  labels->SetName("Label");
  labels->SetNumberOfValues(static_cast<vtkIdType>(mesh.tets.size()));
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) labels->SetValue(static_cast<vtkIdType>(t), mesh.tets[t].label);
  grid->GetCellData()->AddArray(labels);
  // Single precision, as a viewer needs it: the 8-byte doubles' low bits are noise to zlib, which spent more
  // time on this array than on the connectivity.
  const std::vector<double> angles = min_dihedral_per_tet(mesh, threads);
  vtkNew<vtkFloatArray> min_dihedral;
  min_dihedral->SetName("MinDihedral");
  min_dihedral->SetNumberOfValues(static_cast<vtkIdType>(angles.size()));
  for (std::size_t t = 0; t < angles.size(); ++t) min_dihedral->SetValue(static_cast<vtkIdType>(t), static_cast<float>(angles[t]));
  grid->GetCellData()->AddArray(min_dihedral);
  return grid;
}

// File version 4.2, as Slicer writes its own .vtk (most readers do not know 5.1): meshio 5.0 reads a 5.1
// file's "int" arrays as 64-bit (meshio/vtk/_vtk_51.py line 21) and so loses its place in the Label cell
// data, where its 4.2 reader takes them as int32. SPACE=LPS goes in the header, where Slicer looks for it
// in a .vtk (see add_space_lps); a field data string would make meshio fail (it knows no "string" type).
void write_legacy_grid(vtkUnstructuredGrid* grid, const fs::path& file, const std::string& target) {
  vtkNew<vtkUnstructuredGridWriter> writer;
  writer->SetFileTypeToBinary();
  writer->SetFileVersion(42);
  writer->SetHeader("SPACE=LPS mm, volmesh tetrahedral mesh");
  run_writer(writer.Get(), grid, file, target, "VTK");
}

}  // namespace

void write_vtk_legacy(const TetMesh& mesh, const fs::path& file, const std::string& target, int threads) {
  check_edge_nodes(mesh, target);
  const vtkSmartPointer<vtkPoints> points = make_points(mesh);
  write_legacy_grid(tet_grid(mesh, points, threads), file, target);
}

// Each tissue's name as field data: an int array named after it holding (label, 3), the form meshio gives
// (and its Gmsh writer takes) for a .msh's physical names, dimension 3 for a volume. So
// meshio.read(".vtu").field_data names the labels as meshio.read(".msh") does, and a meshio conversion to
// .msh keeps them; Slicer reads only SPACE among the field arrays, and meshio 5.0 reads int arrays (not
// strings, see add_space_lps).
void add_tissue_names(vtkUnstructuredGrid* grid, const TetMesh& mesh, const MeshWriteOptions& options) {
  for (const MeshLabel label : tet_labels(mesh)) {
    vtkNew<vtkIntArray> name;
    name->SetName(label_name(options, label).c_str());
    name->SetNumberOfValues(2);
    name->SetValue(0, label);
    name->SetValue(1, 3);
    grid->GetFieldData()->AddArray(name);
  }
}

void write_vtu(const TetMesh& mesh, const fs::path& file, const fs::path& faces_file, MeshFormat format, const MeshWriteOptions& options,
               const std::string& target) {
  check_edge_nodes(mesh, target);
  const vtkSmartPointer<vtkPoints> points = make_points(mesh);
  const vtkSmartPointer<vtkUnstructuredGrid> grid = tet_grid(mesh, points, options.threads);
  add_tissue_names(grid, mesh, options);

  // The faces share the mesh's point list, so vertex ids mean the same in both files.
  vtkNew<vtkUnstructuredGrid> faces;
  faces->SetPoints(points);
  faces->SetCells(mesh.quadratic() ? VTK_QUADRATIC_TRIANGLE : VTK_TRIANGLE,
                  make_cells(mesh.faces.size(), mesh.quadratic() ? 6 : 3, mesh.node_count(), [&](std::size_t f) { return mesh.face_nodes(f); }));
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
  if (format == MeshFormat::VtuSlicer) {
    add_space_lps(grid);
    add_space_lps(faces);
  }

  write_grid(grid, file, target);
  fs::path faces_target = target;
  faces_target.replace_extension(".faces.vtu");
  write_grid(faces, faces_file, faces_target.string());
}

void write_tissue_vtp(const TissueSurface& surface, const fs::path& file, const std::string& name, const std::string& target) {
  check_tissue_surface(surface, target);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();  // the mesh's coordinates exactly, shared vertices and all
  points->SetNumberOfPoints(static_cast<vtkIdType>(surface.points.size()));
  for (std::size_t i = 0; i < surface.points.size(); ++i) {
    const Vec3& p = surface.points[i];
    points->SetPoint(static_cast<vtkIdType>(i), p.x, p.y, p.z);
  }
  vtkNew<vtkIdTypeArray> offsets, connectivity;
  offsets->SetNumberOfValues(static_cast<vtkIdType>(surface.triangles.size() + 1));
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(surface.triangles.size() * 3));
  vtkIdType k = 0;
  for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
    offsets->SetValue(static_cast<vtkIdType>(t), k);
    for (const std::uint32_t v : surface.triangles[t]) connectivity->SetValue(k++, static_cast<vtkIdType>(v));
  }
  offsets->SetValue(static_cast<vtkIdType>(surface.triangles.size()), k);
  vtkNew<vtkCellArray> triangles;
  triangles->SetData(offsets, connectivity);

  vtkNew<vtkPolyData> data;
  data->SetPoints(points);
  data->SetPolys(triangles);
  vtkNew<vtkIntArray> neighbour;
  neighbour->SetName("Neighbour");
  neighbour->SetNumberOfValues(static_cast<vtkIdType>(surface.neighbour.size()));
  for (std::size_t t = 0; t < surface.neighbour.size(); ++t) neighbour->SetValue(static_cast<vtkIdType>(t), surface.neighbour[t]);
  data->GetCellData()->AddArray(neighbour);
  add_space_lps(data);
  vtkNew<vtkIntArray> label;
  label->SetName("Label");
  label->InsertNextValue(surface.label);
  data->GetFieldData()->AddArray(label);
  vtkNew<vtkStringArray> tissue;
  tissue->SetName("Name");
  tissue->InsertNextValue(name);
  data->GetFieldData()->AddArray(tissue);

  vtkNew<vtkXMLPolyDataWriter> writer;
  set_appended_zlib(writer.Get());
  run_writer(writer.Get(), data, file, target, "VTP");
}

// The value of attribute `key` in the start tag `element` (`<DataArray type="Int32" ...`), empty when absent.
// XML allows white space around '=' and either quote; VTK writes key="value".
std::string xml_attribute(const std::string& element, const std::string& key) {
  for (std::size_t at = element.find(key); at != std::string::npos; at = element.find(key, at + 1)) {
    if (at == 0 || !std::isspace(static_cast<unsigned char>(element[at - 1]))) continue;
    std::size_t p = element.find_first_not_of(" \t\r\n", at + key.size());
    if (p == std::string::npos || element[p] != '=') continue;
    p = element.find_first_not_of(" \t\r\n", p + 1);
    if (p == std::string::npos || (element[p] != '"' && element[p] != '\'')) continue;
    const std::size_t close = element.find(element[p], p + 1);
    return element.substr(p + 1, close == std::string::npos ? std::string::npos : close - p - 1);
  }
  return {};
}

// Bytes per value of a VTK XML array type; 0 for String and Bit, whose length VTK reads from the data.
std::uint64_t vtk_type_bytes(const std::string& type) {
  if (type == "Int8" || type == "UInt8") return 1;
  if (type == "Int16" || type == "UInt16") return 2;
  if (type == "Int32" || type == "UInt32" || type == "Float32") return 4;
  if (type == "Int64" || type == "UInt64" || type == "Float64") return 8;
  return 0;
}

// What VTK 9.1's XML reader trusts without checking, checked first from the file's text (each found by the
// vtu fuzz target):
// - every array has a type VTK knows: one without (`vype="String"`) made it dereference a null array
//   (SIGSEGV in vtkXMLReader::ReadXMLInformation);
// - appended data: VTK sizes its buffers from the block headers before reading the blocks (an 8 KB file
//   whose header claimed 2^32 compressed blocks made it allocate and fill 32 GB, a block size of 0 divided
//   by zero, a block size of 2^64 ran it out of memory). With a compressor, [number of blocks, block size,
//   last block size, compressed size of each block] must fit in the appended section and the compressed
//   blocks with them, each block no larger than its compressor can expand its bytes to; without, the
//   byte count the array starts with;
// - the tuples an appended array must hold: VTK reads that many values whatever the array's header says,
//   so an array shorter than its piece's NumberOfPoints or NumberOfCells made it read past its buffer
//   (SIGSEGV in vtkXMLDataParser::ReadBlock). Known from the section the array is in: Points and
//   PointData, one per point; CellData and the cells' offsets and types, one per cell; field data, its
//   NumberOfTuples. The connectivity's length follows from the offsets and is left to VTK.
// Inline arrays are small in VTK's own files and their data are left to VTK.
void check_before_vtk(const fs::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::size_t appended = text.find("<AppendedData");
  const std::string head = text.substr(0, appended);

  std::size_t start = 0, end = 0;  // the appended bytes, after the '_' marker
  if (appended != std::string::npos) {
    // Only blanks may come between the start tag and the '_' that starts the data: with other bytes there,
    // VTK started its offsets elsewhere and read a block header out of the data (an allocation of 12 TB,
    // found by the vtu fuzz target).
    const std::size_t tag_end = text.find('>', appended);
    const std::size_t marker = tag_end == std::string::npos ? std::string::npos : text.find_first_not_of(" \t\r\n", tag_end + 1);
    const std::size_t close = text.rfind("</AppendedData>");
    if (marker == std::string::npos || text[marker] != '_' || close == std::string::npos || close < marker)
      throw Error(ErrorCode::BadData, name + ": the appended data does not start with '_' after its tag, or has no end");
    start = marker + 1, end = close;
  }
  const std::size_t file_tag = head.find("<VTKFile");
  const std::string vtk_file = file_tag == std::string::npos ? std::string() : head.substr(file_tag, head.find('>', file_tag) - file_tag);
  // Big-endian files are not what volmesh or VTK on this machine write: their appended data are left to VTK.
  const bool check_appended = appended != std::string::npos && xml_attribute(vtk_file, "byte_order") != "BigEndian";
  const std::size_t word = xml_attribute(vtk_file, "header_type") == "UInt64" ? 8 : 4;
  const std::string compressor = xml_attribute(vtk_file, "compressor");
  const bool compressed = !compressor.empty();
  // The most a compressor's output expands back to, per byte: deflate 1032 (its format's limit), LZ4 255
  // (256 here); LZMA has no small bound, so a generous one.
  const std::uint64_t expansion = compressor == "vtkZLibDataCompressor" ? 1032 : compressor == "vtkLZ4DataCompressor" ? 256 : 1 << 16;
  const auto read_word = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (std::size_t b = 0; b < word; ++b) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(text[at + b])) << (8 * b);
    return v;
  };

  std::uint64_t piece_points = 0, piece_cells = 0;
  std::string section;
  for (std::size_t open = head.find('<'); open != std::string::npos; open = head.find('<', open + 1)) {
    const std::size_t stop = head.find('>', open);
    const std::string tag = head.substr(open, stop == std::string::npos ? std::string::npos : stop - open);
    const std::string tag_name = tag.substr(1, tag.find_first_of(" \t\r\n/>", 1) - 1);
    const auto count = [&](const char* key) -> std::uint64_t {
      const std::string value_text = xml_attribute(tag, key);
      char* value_end = nullptr;
      const unsigned long long value = std::strtoull(value_text.c_str(), &value_end, 10);
      if (value_text.empty() || *value_end != '\0' || value_text[0] == '-')
        throw Error(ErrorCode::BadData, name + ": <" + tag_name + "> has " + key + "=\"" + value_text + "\", not a count");
      return value;
    };
    if (tag_name == "Piece") {
      piece_points = count("NumberOfPoints");
      piece_cells = count("NumberOfCells");
    }
    if (tag_name == "Points" || tag_name == "PointData" || tag_name == "CellData" || tag_name == "Cells" || tag_name == "FieldData")
      section = tag_name;
    if (tag_name != "DataArray" && tag_name != "Array") continue;

    const std::string array_name = xml_attribute(tag, "Name");
    const bool in_appended_data = xml_attribute(tag, "format") == "appended";
    const std::string array = name + ": " + (in_appended_data ? "appended " : "") + "array \"" + array_name + "\"";
    const std::string type = xml_attribute(tag, "type");
    const std::uint64_t type_bytes = vtk_type_bytes(type);
    if (type_bytes == 0 && type != "String" && type != "Bit")
      throw Error(ErrorCode::BadData, array + " has type \"" + type + "\", not a VTK array type");
    if (!check_appended || !in_appended_data) continue;

    const std::string offset_text = xml_attribute(tag, "offset");
    char* offset_end = nullptr;
    const unsigned long long offset = std::strtoull(offset_text.c_str(), &offset_end, 10);
    if (offset_text.empty() || *offset_end != '\0' || offset >= end - start) throw Error(ErrorCode::BadData, array + ": offset " + offset_text + " is outside the appended data");
    const std::size_t at = start + offset, left = end - at;
    std::uint64_t stored = 0;  // the array's uncompressed bytes, as its header says
    if (!compressed) {
      if (left < word || read_word(at) > left - word) throw Error(ErrorCode::BadData, array + ": claims more bytes than the file holds");
      stored = read_word(at);
    } else {
      if (left < 3 * word) throw Error(ErrorCode::BadData, array + ": its block header is cut");
      const std::uint64_t blocks = read_word(at), block_size = read_word(at + word), last_size = read_word(at + 2 * word);
      if (blocks > (left - 3 * word) / word) throw Error(ErrorCode::BadData, array + ": claims " + std::to_string(blocks) + " compressed blocks, more than the file holds");
      if (blocks > 0 && (block_size == 0 || last_size > block_size))
        throw Error(ErrorCode::BadData, array + ": block sizes " + std::to_string(block_size) + " and " + std::to_string(last_size) + " (last) are not a compressed array's");
      std::uint64_t room = left - (3 + blocks) * word;
      for (std::uint64_t b = 0; b < blocks; ++b) {
        const std::uint64_t size = read_word(at + (3 + b) * word);
        if (size > room) throw Error(ErrorCode::BadData, array + ": its compressed blocks are longer than the file");
        room -= size;
        // VTK allocates a block's uncompressed size before inflating it: 2^64 - 3 * 2^32 claimed for a few
        // bytes ran it out of memory (found by the vtu fuzz target). No block holds more than its
        // compressor can expand its stored bytes to.
        const std::uint64_t uncompressed = b + 1 == blocks && last_size != 0 ? last_size : block_size;
        if (uncompressed / expansion > size + 1024)
          throw Error(ErrorCode::BadData, array + ": block " + std::to_string(b) + " claims " + std::to_string(uncompressed) + " bytes from " +
                                              std::to_string(size) + " compressed ones, more than " + compressor + " can expand them to");
      }
      // A last block size of 0 means the last block is full (VTK's convention).
      if (blocks > 0 && (__builtin_mul_overflow(blocks - 1, block_size, &stored) ||
                         __builtin_add_overflow(stored, last_size ? last_size : block_size, &stored)))
        throw Error(ErrorCode::BadData, array + ": " + std::to_string(blocks) + " blocks of " + std::to_string(block_size) + " bytes overflow");
    }

    std::uint64_t tuples = 0;
    if (section == "Points" || section == "PointData")
      tuples = piece_points;
    else if (section == "CellData" || (section == "Cells" && (array_name == "offsets" || array_name == "types")))
      tuples = piece_cells;
    else if (section == "FieldData" && !xml_attribute(tag, "NumberOfTuples").empty())
      tuples = count("NumberOfTuples");
    else
      continue;
    if (type_bytes == 0) continue;  // strings and bits: VTK reads them by their own length
    const std::uint64_t components = xml_attribute(tag, "NumberOfComponents").empty() ? 1 : count("NumberOfComponents");
    std::uint64_t needed = 0;
    if (__builtin_mul_overflow(tuples, components, &needed) || __builtin_mul_overflow(needed, type_bytes, &needed) || needed > stored)
      throw Error(ErrorCode::BadData, array + " holds " + std::to_string(stored) + " bytes, fewer than its " + std::to_string(tuples) + " tuples of " +
                                          std::to_string(components) + " " + type + " need");
  }
}

TetMesh read_vtu(const fs::path& path) {
  const std::string name = path.string();
  check_before_vtk(path);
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
  std::vector<std::array<VertexId, 6>> tet_edge_nodes;  // of quadratic tets, as point ids
  for (vtkIdType c = 0; c < n_cells; ++c) {
    const int type = grid->GetCellType(c);
    if (type != VTK_TETRA && type != VTK_QUADRATIC_TETRA) continue;
    const bool quadratic = type == VTK_QUADRATIC_TETRA;
    if (!mesh.tets.empty() && quadratic == tet_edge_nodes.empty())
      throw Error(ErrorCode::BadData, name + ": cell " + std::to_string(c) + " is a " + (quadratic ? "quadratic (type 24)" : "linear (type 10)") +
                                          " tetrahedron after " + (quadratic ? "linear" : "quadratic") +
                                          " ones: volmesh reads meshes of linear or quadratic tetrahedra, not both");
    vtkIdType count = 0;
    const vtkIdType* ids = nullptr;
    grid->GetCellPoints(c, count, ids);
    if (count != (quadratic ? 10 : 4))
      throw Error(ErrorCode::BadData,
                  name + ": cell " + std::to_string(c) + " is a " + (quadratic ? "quadratic " : "") + "tetrahedron with " + std::to_string(count) + " points");
    for (vtkIdType k = 0; k < count; ++k)
      if (ids[k] < 0 || ids[k] >= n_points)
        throw Error(ErrorCode::BadData, name + ": cell " + std::to_string(c) + " names point " +
                                            std::to_string(ids[k]) + " of " + std::to_string(n_points));
    Tet tet;
    for (int k = 0; k < 4; ++k) tet.v[static_cast<std::size_t>(k)] = static_cast<VertexId>(ids[k]);
    if (quadratic) {
      std::array<VertexId, 6> edge_nodes;
      for (int e = 0; e < 6; ++e) edge_nodes[static_cast<std::size_t>(e)] = static_cast<VertexId>(ids[4 + e]);
      tet_edge_nodes.push_back(edge_nodes);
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
  if (tet_edge_nodes.empty())
    mesh.faces = derive_faces(mesh);
  else
    split_edge_nodes(mesh, tet_edge_nodes, name);
  return mesh;
}

}  // namespace volmesh::detail
