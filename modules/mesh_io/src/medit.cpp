// Medit .mesh (ASCII), the format of MMG, Medit, FreeFEM and CGAL's output_to_medit.
//
// A file is a sequence of keywords, each followed by its data: "MeshVersionFormatted 2", "Dimension 3", then
// sections "Name count" followed by count entries of numbers, up to "End". Vertices entries are x y z ref;
// Triangles v1 v2 v3 ref; Tetrahedra v1 v2 v3 v4 ref; vertex numbers are 1-based. '#' starts a comment.
// We write the tet label as the Tetrahedra ref, and the 1-based index of the face's (inside, outside) pair in
// face_label_pairs() as the Triangles ref, since a Medit ref is one integer; comment lines say which pair each
// ref is. Reading keeps the vertices and the tets and derives the faces from the labels.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <locale>

#include "formats.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace {

// `value` as %.17g would write it (17 significant digits read back to the same double), but independent of the
// C locale, which a host program (a Slicer module) may have set to use a decimal comma.
void append_number(std::string& line, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  line.append(buffer, result.ptr);
}

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

// Whitespace-separated tokens with '#' comments skipped, and the line of each, for messages.
class Tokens {
 public:
  explicit Tokens(std::string text) : text_(std::move(text)) {}

  // The next token, or an empty view at the end of the file.
  std::string_view next() {
    skip_blanks();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_])) && text_[pos_] != '#') ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  std::string_view peek() {
    const std::size_t pos = pos_, line = line_;
    const std::string_view token = next();
    pos_ = pos;
    line_ = line;
    return token;
  }

  // The line of the token last returned by next() (or of the end of the file).
  std::size_t line() const { return line_; }
  std::size_t remaining() const { return text_.size() - pos_; }

 private:
  void skip_blanks() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else {
        break;
      }
    }
  }

  std::string text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

bool parse_integer(std::string_view token, long long& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

bool parse_real(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size() && std::isfinite(value);
}

class Reader {
 public:
  Reader(const std::filesystem::path& path, std::string text) : source_(path.string()), tokens_(std::move(text)) {}

  TetMesh read() {
    TetMesh mesh;
    bool have_vertices = false, have_tets = false;
    for (std::string_view token = tokens_.next(); !token.empty(); token = tokens_.next()) {
      double number;
      if (parse_real(token, number))
        fail("'" + std::string(token) + "' where a keyword belongs (an entry count too small?)");
      section_ = std::string(token);
      const std::string keyword = lower(token);
      if (keyword == "end") break;
      if (keyword == "meshversionformatted") {
        // The version only sets the width of binary numbers; any of 1..4 reads the same in ASCII.
        const long long version = integer("the version");
        if (version < 1 || version > 4) fail("MeshVersionFormatted " + std::to_string(version) + " is not 1 to 4");
      } else if (keyword == "dimension") {
        const long long dimension = integer("the dimension");
        if (dimension != 3)
          throw Error(ErrorCode::BadData, source_ + ": line " + std::to_string(tokens_.line()) + ": Dimension " +
                                              std::to_string(dimension) + ": only 3D meshes are read");
        have_dimension_ = true;
      } else if (keyword == "vertices") {
        if (have_vertices) fail("a second Vertices section");
        read_vertices(mesh);
        have_vertices = true;
      } else if (keyword == "tetrahedra") {
        if (have_tets) fail("a second Tetrahedra section");
        read_tets(mesh);
        have_tets = true;
      } else {
        skip_section();
      }
    }
    if (!have_dimension_) throw Error(ErrorCode::BadData, source_ + ": no Dimension keyword (not a Medit mesh?)");
    if (!have_vertices) throw Error(ErrorCode::BadData, source_ + ": no Vertices section");
    if (!have_tets) throw Error(ErrorCode::BadData, source_ + ": no Tetrahedra section (a surface mesh?)");
    // Checked after the whole file: Medit does not require Vertices before Tetrahedra.
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      for (VertexId v : mesh.tets[t].v)
        if (v >= mesh.points.size())
          throw Error(ErrorCode::BadData, source_ + ": Tetrahedra entry " + std::to_string(t + 1) + ": vertex " +
                                              std::to_string(v + 1) + " out of range 1.." +
                                              std::to_string(mesh.points.size()));
    mesh.faces = derive_faces(mesh);
    return mesh;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::BadData,
                source_ + ": line " + std::to_string(tokens_.line()) + ": " + section_ + ": " + what);
  }

  // What is being read, for messages; built only on failure, as reading calls these per number.
  std::string describe(const char* what) const {
    if (entry_ == 0) return what;
    return "entry " + std::to_string(entry_) + " of " + std::to_string(expected_) + " (" + what + ")";
  }

  std::string_view value(const char* what) {
    const std::string_view token = tokens_.next();
    if (token.empty()) fail("file ends before " + describe(what) + " (truncated?)");
    return token;
  }

  long long integer(const char* what) {
    long long result;
    const std::string_view token = value(what);
    if (!parse_integer(token, result)) fail(describe(what) + ": '" + std::string(token) + "' is not an integer");
    return result;
  }

  double real(const char* what) {
    double result;
    const std::string_view token = value(what);
    if (!parse_real(token, result)) fail(describe(what) + ": '" + std::string(token) + "' is not a finite number");
    return result;
  }

  // A section's entry count, checked against what is left of the file (`width` numbers per entry, each at
  // least one character and a separator) before anything is allocated for it.
  std::size_t count(long long width) {
    if (!have_dimension_) fail("comes before the Dimension keyword");
    const long long n = integer("the entry count");
    if (n < 0 || n > static_cast<long long>(std::numeric_limits<VertexId>::max()))
      fail("entry count " + std::to_string(n) + " is out of range");
    if (n > 0 && static_cast<unsigned long long>(2 * n * width - 1) > tokens_.remaining())
      fail("entry count " + std::to_string(n) + " is more than the rest of the file holds (truncated?)");
    return static_cast<std::size_t>(n);
  }

  void read_vertices(TetMesh& mesh) {
    expected_ = count(4);
    mesh.points.resize(expected_);
    for (entry_ = 1; entry_ <= expected_; ++entry_) {
      Vec3& p = mesh.points[entry_ - 1];
      for (int k = 0; k < 3; ++k) p[k] = real("coordinate");
      integer("ref");
    }
    entry_ = 0;
  }

  void read_tets(TetMesh& mesh) {
    expected_ = count(5);
    mesh.tets.resize(expected_);
    for (entry_ = 1; entry_ <= expected_; ++entry_) {
      Tet& tet = mesh.tets[entry_ - 1];
      for (VertexId& v : tet.v) {
        const long long id = integer("vertex");
        if (id < 1 || id > std::numeric_limits<VertexId>::max())
          fail(describe("vertex") + ": " + std::to_string(id) + " is out of range");
        v = static_cast<VertexId>(id - 1);
      }
      const long long ref = integer("ref");
      if (ref < std::numeric_limits<MeshLabel>::min() || ref > std::numeric_limits<MeshLabel>::max())
        fail(describe("ref") + ": " + std::to_string(ref) + " does not fit a 32-bit label");
      tet.label = static_cast<MeshLabel>(ref);
    }
    entry_ = 0;
  }

  // Sections we do not use (Triangles, Edges, Corners, Ridges, Normals, ...) have entries of different widths,
  // some depending on the dimension; rather than a table of them, skip the numbers up to the next keyword,
  // which must then be a whole number of entries.
  void skip_section() {
    long long n;
    const std::string_view token = tokens_.next();
    if (!parse_integer(token, n) || n < 0)
      fail(token.empty() ? "file ends before the entry count"
                         : "'" + std::string(token) + "' is not an entry count (unknown keyword?)");
    long long values = 0;
    double number;
    for (; parse_real(tokens_.peek(), number); ++values) tokens_.next();
    if (n == 0 ? values != 0 : values < n || values % n != 0)
      fail(std::to_string(values) + " numbers do not make " + std::to_string(n) + " entries (truncated?)");
  }

  std::string source_;
  Tokens tokens_;
  std::string section_ = "start of file";
  bool have_dimension_ = false;
  std::size_t expected_ = 0;  // entries in the section being read
  std::size_t entry_ = 0;     // 1-based entry being read, 0 outside entries
};

}  // namespace

void write_medit(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options,
                 const std::string& target) {
  std::ofstream out = open_for_writing(file, target);
  out.imbue(std::locale::classic());  // no digit grouping from a host program's global locale
  const std::vector<std::array<MeshLabel, 2>> pairs = face_label_pairs(mesh);

  std::string line;
  out << "MeshVersionFormatted 2\nDimension 3\n\nVertices\n" << mesh.points.size() << '\n';
  for (const Vec3& p : mesh.points) {
    line.clear();
    for (int k = 0; k < 3; ++k) {
      append_number(line, p[k]);
      line += ' ';
    }
    line += "0\n";
    out << line;
  }

  out << "\n# Triangle refs: the (inside, outside) tet labels the triangle separates\n";
  for (std::size_t i = 0; i < pairs.size(); ++i)
    out << "# ref " << i + 1 << " = " << pair_name(options, pairs[i][0], pairs[i][1]) << " (labels " << pairs[i][0]
        << ' ' << pairs[i][1] << ")\n";
  out << "Triangles\n" << mesh.faces.size() << '\n';
  for (const Face& f : mesh.faces) {
    const auto ref =
        std::lower_bound(pairs.begin(), pairs.end(), std::array<MeshLabel, 2>{f.inside, f.outside}) - pairs.begin() + 1;
    out << f.v[0] + 1 << ' ' << f.v[1] + 1 << ' ' << f.v[2] + 1 << ' ' << ref << '\n';
  }

  out << "\nTetrahedra\n" << mesh.tets.size() << '\n';
  for (const Tet& t : mesh.tets)
    out << t.v[0] + 1 << ' ' << t.v[1] + 1 << ' ' << t.v[2] + 1 << ' ' << t.v[3] + 1 << ' ' << t.label << '\n';
  out << "\nEnd\n";
  close_checked(out, target);
}

TetMesh read_medit(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::NoInput, path.string() + ": cannot open");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(ErrorCode::NoInput, path.string() + ": read failed");
  return Reader(path, std::move(text)).read();
}

}  // namespace volmesh::detail
