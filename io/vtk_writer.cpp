// ParaView output writers: VTK library (FERRO_HAVE_VTK) or a built-in VTK XML writer.
#include "io/vtk_writer.h"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "kernels/exec.h"

#ifdef FERRO_HAVE_VTK
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellType.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkErrorCode.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLReader.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>
#endif

namespace fs = std::filesystem;

namespace ferro {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

// Renames tmp onto path (atomic on POSIX within one file system); removes tmp on failure.
void commit_tmp(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(tmp.c_str());
    fail("cannot rename " + tmp + " to " + path + ": " + err);
  }
}

// Shortest text that reads back as the same double.
std::string format_double(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void check_format(const std::string& format) {
  if (format != "vtu" && format != "vtp")
    fail("point output format must be \"vtu\" or \"vtp\", got \"" + format + "\"");
}

void check_series_format(const std::string& format) {
  if (format != "vtu" && format != "vtp" && format != "vti")
    fail("series output format must be \"vtu\", \"vtp\" or \"vti\", got \"" + format + "\"");
}

// `what` ("point cloud", "image grid") prefixes the messages.
void check_arrays(const std::vector<PointArray>& arrays, size_t n, const std::string& what) {
  for (const PointArray& a : arrays) {
    if (a.name.empty()) fail(what + ": an array has no name");
    if (a.components < 1) fail(what + ": array '" + a.name + "' has no components");
    const size_t want = n * static_cast<size_t>(a.components);
    const size_t have = a.is_int ? a.i32.size() : a.f32.size();
    if (have != want)
      fail(what + ": array '" + a.name + "' has " + std::to_string(have) + " values, expected " +
           std::to_string(want));
  }
}

void check_cloud(const PointCloud& cloud) {
  if (cloud.xyz.size() % 3 != 0) fail("point cloud: xyz size is not a multiple of 3");
  const size_t n = cloud.size();
  if (n > static_cast<size_t>(INT32_MAX)) fail("point cloud: too many points for one file");
  check_arrays(cloud.arrays, n, "point cloud");
  if (!cloud.triangles.empty()) {
    if (!cloud.line_offsets.empty()) fail("point cloud: both lines and triangles");
    if (cloud.triangles.size() % 3) fail("point cloud: triangles is not a multiple of 3 indices");
    for (int32_t v : cloud.triangles)
      if (v < 0 || static_cast<size_t>(v) >= n)
        fail("point cloud: triangle index " + std::to_string(v) + " outside 0.." +
             std::to_string(n ? n - 1 : 0));
  }
  const std::vector<int64_t>& o = cloud.line_offsets;
  if (o.empty()) return;
  if (o.size() - 1 > static_cast<size_t>(INT32_MAX))
    fail("point cloud: too many lines for one file");
  if (o.front() != 0)
    fail("point cloud: line_offsets[0] is " + std::to_string(o.front()) + ", must be 0");
  for (size_t k = 1; k < o.size(); ++k)
    if (o[k] < o[k - 1])
      fail("point cloud: line_offsets decrease at index " + std::to_string(k) + " (" +
           std::to_string(o[k - 1]) + " then " + std::to_string(o[k]) + ")");
  if (o.back() != static_cast<int64_t>(n))
    fail("point cloud: line_offsets end at " + std::to_string(o.back()) +
         ", must end at the number of points (" + std::to_string(n) + ")");
}

void check_image(const ImageGrid& g) {
  static const char* axis[3] = {"x", "y", "z"};
  size_t n = 1;
  for (int k = 0; k < 3; ++k) {
    if (g.dims[k] < 1)
      fail(std::string("image grid: dims[") + axis[k] + "] is " + std::to_string(g.dims[k]) +
           ", must be >= 1");
    if (!std::isfinite(g.spacing[k]) || !(g.spacing[k] > 0))
      fail(std::string("image grid: spacing[") + axis[k] + "] is " + format_double(g.spacing[k]) +
           ", must be finite and > 0");
    if (!std::isfinite(g.origin[k]))
      fail(std::string("image grid: origin[") + axis[k] + "] is " + format_double(g.origin[k]) +
           ", must be finite");
    n *= static_cast<size_t>(g.dims[k]);
    if (n > static_cast<size_t>(INT32_MAX)) fail("image grid: too many points for one file");
  }
  check_arrays(g.arrays, n, "image grid");
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string xml_unescape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const size_t semi = s.find(';', i);
    if (semi == std::string::npos) {
      out += s[i];
      continue;
    }
    const std::string ent = s.substr(i + 1, semi - i - 1);
    if (ent == "amp")
      out += '&';
    else if (ent == "lt")
      out += '<';
    else if (ent == "gt")
      out += '>';
    else if (ent == "quot")
      out += '"';
    else if (ent == "apos")
      out += '\'';
    else {
      out += s[i];
      continue;
    }
    i = semi;
  }
  return out;
}

// ---- Built-in VTK XML writer ----

class Base64 {
 public:
  explicit Base64(std::string& out) : out_(out) {}
  ~Base64() { flush(); }
  void put(const void* data, size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) {
      buf_[len_++] = p[i];
      if (len_ == 3) emit();
    }
  }
  void flush() {
    if (len_ == 0) return;
    const size_t n = len_;
    for (size_t i = len_; i < 3; ++i) buf_[i] = 0;
    len_ = 3;
    emit();
    for (size_t i = n + 1; i < 4; ++i) out_[out_.size() - 4 + i] = '=';
  }

 private:
  void emit() {
    static const char* tab = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const unsigned v = (unsigned(buf_[0]) << 16) | (unsigned(buf_[1]) << 8) | unsigned(buf_[2]);
    out_ += tab[(v >> 18) & 63];
    out_ += tab[(v >> 12) & 63];
    out_ += tab[(v >> 6) & 63];
    out_ += tab[v & 63];
    len_ = 0;
  }
  std::string& out_;
  unsigned char buf_[3] = {0, 0, 0};
  size_t len_ = 0;
};

bool little_endian() {
  const uint16_t one = 1;
  unsigned char c;
  std::memcpy(&c, &one, 1);
  return c == 1;
}

// One <DataArray format="binary">: base64 of (UInt32 byte count + raw data) as a single stream,
// which is what VTK's reader expects for uncompressed binary data.
template <typename T>
void builtin_array(std::string& out, const char* type, const std::string& name, int components,
                   const T* data, size_t count, const char* indent) {
  out += indent;
  out += "<DataArray type=\"";
  out += type;
  out += '"';
  if (!name.empty()) out += " Name=\"" + xml_escape(name) + '"';
  if (components > 1) out += " NumberOfComponents=\"" + std::to_string(components) + '"';
  out += " format=\"binary\">\n";
  out += indent;
  out += "  ";
  const size_t bytes = count * sizeof(T);
  if (bytes > UINT32_MAX) fail("array '" + name + "' too large for the built-in VTK writer");
  {
    Base64 b64(out);
    const uint32_t header = static_cast<uint32_t>(bytes);
    b64.put(&header, sizeof header);
    if (bytes) b64.put(data, bytes);
  }
  out += '\n';
  out += indent;
  out += "</DataArray>\n";
}

// <?xml ...?> and the <VTKFile> start tag of a built-in file of `type`.
std::string builtin_file_start(const char* type) {
  return std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"") + type +
         "\" version=\"1.0\" byte_order=\"" + (little_endian() ? "LittleEndian" : "BigEndian") +
         "\" header_type=\"UInt32\">\n";
}

void builtin_point_data(std::string& out, const std::vector<PointArray>& arrays) {
  out += "      <PointData>\n";
  for (const PointArray& a : arrays) {
    if (a.is_int)
      builtin_array(out, "Int32", a.name, a.components, a.i32.data(), a.i32.size(), "        ");
    else
      builtin_array(out, "Float32", a.name, a.components, a.f32.data(), a.f32.size(), "        ");
  }
  out += "      </PointData>\n";
  out += "      <CellData>\n      </CellData>\n";
}

std::string builtin_xml(const PointCloud& cloud, const std::string& format) {
  const bool vtu = format == "vtu";
  const bool lines = !cloud.line_offsets.empty();
  const bool tris = !cloud.triangles.empty();
  const size_t n = cloud.size();
  const size_t ncells = tris ? cloud.triangles.size() / 3 : lines ? cloud.lines() : n;
  const std::string ns = std::to_string(n), cs = std::to_string(ncells);
  std::string out;
  // base64 is 4/3 of the bytes; reserve roughly.
  size_t bytes = cloud.xyz.size() * 4 + n * 4 + ncells * (vtu ? 5 : 4);
  for (const PointArray& a : cloud.arrays) bytes += n * a.components * 4;
  out.reserve(bytes * 4 / 3 + 4096);

  const char* type = vtu ? "UnstructuredGrid" : "PolyData";
  out += builtin_file_start(type);
  out += std::string("  <") + type + ">\n";
  if (vtu)
    out += "    <Piece NumberOfPoints=\"" + ns + "\" NumberOfCells=\"" + cs + "\">\n";
  else if (tris)
    out += "    <Piece NumberOfPoints=\"" + ns +
           "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" + cs +
           "\">\n";
  else if (lines)
    out += "    <Piece NumberOfPoints=\"" + ns + "\" NumberOfVerts=\"0\" NumberOfLines=\"" + cs +
           "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  else
    out += "    <Piece NumberOfPoints=\"" + ns + "\" NumberOfVerts=\"" + ns +
           "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";

  builtin_point_data(out, cloud.arrays);

  out += "      <Points>\n";
  builtin_array(out, "Float32", "Points", 3, cloud.xyz.data(), cloud.xyz.size(), "        ");
  out += "      </Points>\n";

  // Cells use the points in order: connectivity 0..n-1; offsets are the cells' end offsets.
  std::vector<int32_t> conn(n), offs(ncells);
  if (tris)
    conn = cloud.triangles;
  else
    for (size_t i = 0; i < n; ++i) conn[i] = static_cast<int32_t>(i);
  for (size_t c = 0; c < ncells; ++c)
    offs[c] = static_cast<int32_t>(tris    ? static_cast<int64_t>(3 * (c + 1))
                                   : lines ? cloud.line_offsets[c + 1]
                                           : static_cast<int64_t>(c + 1));
  const char* cells = vtu ? "Cells" : tris ? "Polys" : lines ? "Lines" : "Verts";
  out += std::string("      <") + cells + ">\n";
  builtin_array(out, "Int32", "connectivity", 1, conn.data(), conn.size(), "        ");
  builtin_array(out, "Int32", "offsets", 1, offs.data(), ncells, "        ");
  if (vtu) {
    // VTK_TRIANGLE, VTK_POLY_LINE or VTK_VERTEX
    std::vector<uint8_t> types(ncells, tris ? 5 : lines ? 4 : 1);
    builtin_array(out, "UInt8", "types", 1, types.data(), ncells, "        ");
  }
  out += std::string("      </") + cells + ">\n";
  out += "    </Piece>\n";
  out += std::string("  </") + type + ">\n";
  out += "</VTKFile>\n";
  return out;
}

std::string builtin_image_xml(const ImageGrid& g) {
  std::string extent;
  for (int k = 0; k < 3; ++k)
    extent += std::string(k ? " " : "") + "0 " + std::to_string(g.dims[k] - 1);
  auto vec3 = [](const std::array<double, 3>& v) {
    return format_double(v[0]) + " " + format_double(v[1]) + " " + format_double(v[2]);
  };
  std::string out;
  size_t bytes = 0;
  for (const PointArray& a : g.arrays) bytes += g.points() * a.components * 4;
  out.reserve(bytes * 4 / 3 + 4096);
  out += builtin_file_start("ImageData");
  out += "  <ImageData WholeExtent=\"" + extent + "\" Origin=\"" + vec3(g.origin) +
         "\" Spacing=\"" + vec3(g.spacing) + "\" Direction=\"1 0 0 0 1 0 0 0 1\">\n";
  out += "    <Piece Extent=\"" + extent + "\">\n";
  builtin_point_data(out, g.arrays);
  out += "    </Piece>\n";
  out += "  </ImageData>\n";
  out += "</VTKFile>\n";
  return out;
}

#ifdef FERRO_HAVE_VTK

// Collects VTK error messages of one object so failures become exceptions with a reason.
struct VtkErrors {
  std::string text;
  vtkSmartPointer<vtkCallbackCommand> cb;
  explicit VtkErrors(vtkObject* obj) {
    cb = vtkSmartPointer<vtkCallbackCommand>::New();
    cb->SetClientData(this);
    cb->SetCallback([](vtkObject*, unsigned long, void* self, void* data) {
      auto* me = static_cast<VtkErrors*>(self);
      if (!me->text.empty()) me->text += "; ";
      if (data) me->text += static_cast<const char*>(data);
    });
    obj->AddObserver(vtkCommand::ErrorEvent, cb);
  }
};

// A VTK that reports a failed allocation by leaving the array short (and a log line) gets a
// resource failure (exit 4) here. ParaView 5.11's VTK (Debian's paraview-dev) aborts inside
// SetNumberOfTuples instead, so there a frame too large for the memory left still aborts.
template <typename A>
void size_or_throw(A* arr, vtkIdType tuples) {
  arr->SetNumberOfTuples(tuples);
  if (arr->GetNumberOfTuples() != tuples)
    throw OutOfMemory("out of host memory: cannot allocate a VTK array of " +
                      std::to_string(tuples) + " tuples for the output");
}

vtkSmartPointer<vtkDataArray> to_vtk(const PointArray& a, vtkIdType n) {
  vtkSmartPointer<vtkDataArray> arr;
  if (a.is_int) {
    auto ia = vtkSmartPointer<vtkIntArray>::New();
    ia->SetNumberOfComponents(a.components);
    size_or_throw(ia.Get(), n);
    if (n) std::memcpy(ia->GetPointer(0), a.i32.data(), a.i32.size() * sizeof(int32_t));
    arr = ia;
  } else {
    auto fa = vtkSmartPointer<vtkFloatArray>::New();
    fa->SetNumberOfComponents(a.components);
    size_or_throw(fa.Get(), n);
    if (n) std::memcpy(fa->GetPointer(0), a.f32.data(), a.f32.size() * sizeof(float));
    arr = fa;
  }
  arr->SetName(a.name.c_str());
  return arr;
}

void add_point_arrays(vtkPointData* pd, const std::vector<PointArray>& arrays, vtkIdType n) {
  for (const PointArray& a : arrays) pd->AddArray(to_vtk(a, n));
}

template <typename Grid>
void fill_vtk(Grid* grid, const PointCloud& cloud) {
  const vtkIdType n = static_cast<vtkIdType>(cloud.size());
  auto xyz = vtkSmartPointer<vtkFloatArray>::New();
  xyz->SetNumberOfComponents(3);
  size_or_throw(xyz.Get(), n);
  if (n) std::memcpy(xyz->GetPointer(0), cloud.xyz.data(), cloud.xyz.size() * sizeof(float));
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetData(xyz);
  grid->SetPoints(points);
  add_point_arrays(grid->GetPointData(), cloud.arrays, n);
}

// The cloud's cells over its points in order: one vertex per point, or one cell per polyline.
vtkSmartPointer<vtkCellArray> point_cells(const PointCloud& cloud) {
  const vtkIdType n = static_cast<vtkIdType>(cloud.size());
  const bool lines = !cloud.line_offsets.empty();
  const bool tris = !cloud.triangles.empty();
  const vtkIdType ncells = tris    ? static_cast<vtkIdType>(cloud.triangles.size() / 3)
                           : lines ? static_cast<vtkIdType>(cloud.lines())
                                   : n;
  auto offsets = vtkSmartPointer<vtkIdTypeArray>::New();
  auto conn = vtkSmartPointer<vtkIdTypeArray>::New();
  size_or_throw(offsets.Get(), ncells + 1);
  size_or_throw(conn.Get(), tris ? static_cast<vtkIdType>(cloud.triangles.size()) : n);
  if (tris)
    for (size_t i = 0; i < cloud.triangles.size(); ++i)
      conn->SetValue(static_cast<vtkIdType>(i), cloud.triangles[i]);
  else
    for (vtkIdType i = 0; i < n; ++i) conn->SetValue(i, i);
  for (vtkIdType c = 0; c <= ncells; ++c)
    offsets->SetValue(c, tris ? 3 * c : lines ? static_cast<vtkIdType>(cloud.line_offsets[c]) : c);
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  cells->SetData(offsets, conn);
  return cells;
}

template <typename Writer>
void run_vtk_writer(Writer* writer, const std::string& tmp) {
  VtkErrors errors(writer);
  writer->SetFileName(tmp.c_str());
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetHeaderTypeToUInt64();
  errno = 0;
  const int ok = writer->Write();
  const int err = errno;
  if (!ok || writer->GetErrorCode() != 0 || !errors.text.empty()) {
    std::remove(tmp.c_str());
    const std::string what =
        "VTK could not write " + tmp + (errors.text.empty() ? "" : ": " + errors.text);
    if (writer->GetErrorCode() == vtkErrorCode::OutOfDiskSpaceError || errno_is_disk_full(err))
      throw DiskFull("disk full: " + what);
    fail(what);
  }
}

// Creates path + ".tmp" and returns its name: a clean error (and no VTK pipeline noise) when the
// directory is missing or read-only.
std::string open_tmp(const std::string& path) {
  const std::string tmp = path + ".tmp";
  std::ofstream probe(tmp, std::ios::binary | std::ios::trunc);
  if (!probe) fail("cannot open " + tmp + " for writing: " + std::strerror(errno));
  return tmp;
}

void write_points_vtk(const std::string& path, const PointCloud& cloud, const std::string& format) {
  const std::string tmp = open_tmp(path);
  const bool lines = !cloud.line_offsets.empty();
  if (format == "vtu") {
    auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
    fill_vtk(grid.Get(), cloud);
    grid->SetCells(!cloud.triangles.empty() ? VTK_TRIANGLE
                   : lines                  ? VTK_POLY_LINE
                                            : VTK_VERTEX,
                   point_cells(cloud));
    auto writer = vtkSmartPointer<vtkXMLUnstructuredGridWriter>::New();
    writer->SetInputData(grid);
    run_vtk_writer(writer.Get(), tmp);
  } else {
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    fill_vtk(poly.Get(), cloud);
    if (!cloud.triangles.empty())
      poly->SetPolys(point_cells(cloud));
    else if (lines)
      poly->SetLines(point_cells(cloud));
    else
      poly->SetVerts(point_cells(cloud));
    auto writer = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    writer->SetInputData(poly);
    run_vtk_writer(writer.Get(), tmp);
  }
  commit_tmp(tmp, path);
}

void write_image_vtk(const std::string& path, const ImageGrid& g) {
  const std::string tmp = open_tmp(path);
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(g.dims[0], g.dims[1], g.dims[2]);
  image->SetOrigin(g.origin[0], g.origin[1], g.origin[2]);
  image->SetSpacing(g.spacing[0], g.spacing[1], g.spacing[2]);
  add_point_arrays(image->GetPointData(), g.arrays, static_cast<vtkIdType>(g.points()));
  auto writer = vtkSmartPointer<vtkXMLImageDataWriter>::New();
  writer->SetInputData(image);
  run_vtk_writer(writer.Get(), tmp);
  commit_tmp(tmp, path);
}

std::vector<PointArray> from_vtk(vtkPointData* pd, vtkIdType n) {
  std::vector<PointArray> arrays;
  for (int j = 0; j < pd->GetNumberOfArrays(); ++j) {
    vtkDataArray* arr = pd->GetArray(j);
    if (!arr) continue;  // not a numeric array
    PointArray a;
    a.name = arr->GetName() ? arr->GetName() : "";
    a.components = arr->GetNumberOfComponents();
    const int type = arr->GetDataType();
    a.is_int = !(type == VTK_FLOAT || type == VTK_DOUBLE);
    const size_t count = static_cast<size_t>(n) * a.components;
    if (a.is_int)
      a.i32.resize(count);
    else
      a.f32.resize(count);
    for (vtkIdType i = 0; i < n; ++i)
      for (int k = 0; k < a.components; ++k) {
        const double v = arr->GetComponent(i, k);
        const size_t idx = static_cast<size_t>(i) * a.components + k;
        if (a.is_int)
          a.i32[idx] = static_cast<int32_t>(v);
        else
          a.f32[idx] = static_cast<float>(v);
      }
    arrays.push_back(std::move(a));
  }
  return arrays;
}

// line_offsets of polyline `cells` that use the n points in order, as write_points() writes
// them; throws for other layouts (files not written by ferro).
std::vector<int64_t> polyline_offsets(vtkCellArray* cells, vtkIdType n, const std::string& path) {
  std::vector<int64_t> offsets;
  offsets.reserve(static_cast<size_t>(cells->GetNumberOfCells()) + 1);
  offsets.push_back(0);
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkIdType next = 0;
  for (vtkIdType c = 0; c < cells->GetNumberOfCells(); ++c) {
    cells->GetCellAtId(c, ids);
    for (vtkIdType j = 0; j < ids->GetNumberOfIds(); ++j)
      if (ids->GetId(j) != next++)
        fail(path + ": polyline " + std::to_string(c) + " does not take the points in order");
    offsets.push_back(static_cast<int64_t>(next));
  }
  if (next != n)
    fail(path + ": the polylines use " + std::to_string(next) + " of " + std::to_string(n) +
         " points");
  return offsets;
}

void read_cells(vtkPolyData* poly, PointCloud& cloud, const std::string& path) {
  if (poly->GetNumberOfPolys() > 0) {  // a triangle mesh
    vtkCellArray* cells = poly->GetPolys();
    auto ids = vtkSmartPointer<vtkIdList>::New();
    for (cells->InitTraversal(); cells->GetNextCell(ids);) {
      if (ids->GetNumberOfIds() != 3) fail(path + ": a polygon that is not a triangle");
      for (int k = 0; k < 3; ++k) cloud.triangles.push_back(static_cast<int32_t>(ids->GetId(k)));
    }
    return;
  }
  if (poly->GetNumberOfLines() == 0) return;  // vertices
  if (poly->GetNumberOfVerts() || poly->GetNumberOfStrips() || poly->GetNumberOfPolys())
    fail(path + ": lines mixed with other cells");
  cloud.line_offsets = polyline_offsets(poly->GetLines(), poly->GetNumberOfPoints(), path);
}

void read_cells(vtkUnstructuredGrid* grid, PointCloud& cloud, const std::string& path) {
  const vtkIdType ncells = grid->GetNumberOfCells();
  if (ncells == 0 || grid->GetCellType(0) != VTK_POLY_LINE) return;  // vertices
  for (vtkIdType c = 0; c < ncells; ++c)
    if (grid->GetCellType(c) != VTK_POLY_LINE) fail(path + ": polylines mixed with other cells");
  cloud.line_offsets = polyline_offsets(grid->GetCells(), grid->GetNumberOfPoints(), path);
}

template <typename Reader>
PointCloud read_with(const std::string& path) {
  auto reader = vtkSmartPointer<Reader>::New();
  VtkErrors errors(reader);
  if (!reader->CanReadFile(path.c_str())) fail("VTK cannot read " + path);
  reader->SetFileName(path.c_str());
  reader->Update();
  auto* data = reader->GetOutput();
  if (!errors.text.empty() || !data) fail("VTK failed to read " + path + ": " + errors.text);

  PointCloud cloud;
  const vtkIdType n = data->GetNumberOfPoints();
  cloud.xyz.resize(static_cast<size_t>(n) * 3);
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    data->GetPoint(i, p);
    for (int k = 0; k < 3; ++k) cloud.xyz[3 * i + k] = static_cast<float>(p[k]);
  }
  cloud.arrays = from_vtk(data->GetPointData(), n);
  read_cells(data, cloud, path);
  return cloud;
}

std::string extension_of(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  return ext;
}

#endif  // FERRO_HAVE_VTK

// Reads the value of attribute `name` inside one XML tag's text, or "" if absent.
bool xml_attr(const std::string& tag, const std::string& name, std::string& value) {
  size_t pos = 0;
  while ((pos = tag.find(name, pos)) != std::string::npos) {
    const bool starts = pos > 0 && std::isspace(static_cast<unsigned char>(tag[pos - 1]));
    size_t p = pos + name.size();
    while (p < tag.size() && std::isspace(static_cast<unsigned char>(tag[p]))) ++p;
    if (starts && p < tag.size() && tag[p] == '=') {
      ++p;
      while (p < tag.size() && std::isspace(static_cast<unsigned char>(tag[p]))) ++p;
      if (p < tag.size() && (tag[p] == '"' || tag[p] == '\'')) {
        const char q = tag[p];
        const size_t end = tag.find(q, p + 1);
        if (end == std::string::npos) return false;
        value = xml_unescape(tag.substr(p + 1, end - p - 1));
        return true;
      }
    }
    pos += name.size();
  }
  return false;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot open " + tmp + " for writing: " + std::strerror(errno));
    errno = 0;
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      const int err = errno;
      out.close();
      std::remove(tmp.c_str());
      if (errno_is_disk_full(err)) throw DiskFull("disk full: cannot write " + tmp);
      fail("error writing " + tmp);
    }
  }
  commit_tmp(tmp, path);
}

void write_points_builtin(const std::string& path, const PointCloud& cloud,
                          const std::string& format) {
  check_format(format);
  check_cloud(cloud);
  write_file_atomic(path, builtin_xml(cloud, format));
}

void write_points(const std::string& path, const PointCloud& cloud, const std::string& format) {
  check_format(format);
  check_cloud(cloud);
#ifdef FERRO_HAVE_VTK
  write_points_vtk(path, cloud, format);
#else
  write_file_atomic(path, builtin_xml(cloud, format));
#endif
}

void write_image_builtin(const std::string& path, const ImageGrid& g) {
  check_image(g);
  write_file_atomic(path, builtin_image_xml(g));
}

void write_image(const std::string& path, const ImageGrid& g) {
  check_image(g);
#ifdef FERRO_HAVE_VTK
  write_image_vtk(path, g);
#else
  write_file_atomic(path, builtin_image_xml(g));
#endif
}

PointCloud read_points(const std::string& path) {
#ifdef FERRO_HAVE_VTK
  const std::string ext = extension_of(path);
  if (ext == "vtu") return read_with<vtkXMLUnstructuredGridReader>(path);
  if (ext == "vtp") return read_with<vtkXMLPolyDataReader>(path);
  fail("read_points: unknown extension of " + path + " (expected .vtu or .vtp)");
#else
  fail("read_points(" + path + "): ferro was built without VTK");
#endif
}

ImageGrid read_image(const std::string& path) {
#ifdef FERRO_HAVE_VTK
  auto reader = vtkSmartPointer<vtkXMLImageDataReader>::New();
  VtkErrors errors(reader);
  if (!reader->CanReadFile(path.c_str())) fail("VTK cannot read " + path);
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!errors.text.empty() || !image) fail("VTK failed to read " + path + ": " + errors.text);
  ImageGrid g;
  int extent[6];
  image->GetExtent(extent);
  double origin[3], spacing[3];
  image->GetOrigin(origin);
  image->GetSpacing(spacing);
  for (int k = 0; k < 3; ++k) {
    g.dims[k] = extent[2 * k + 1] - extent[2 * k] + 1;
    g.spacing[k] = spacing[k];
    g.origin[k] = origin[k] + extent[2 * k] * spacing[k];  // 0 for files written above
  }
  g.arrays = from_vtk(image->GetPointData(), image->GetNumberOfPoints());
  return g;
#else
  fail("read_image(" + path + "): ferro was built without VTK");
#endif
}

// ---- PvdSeries ----

PvdSeries::PvdSeries(std::string dir, std::string base, std::string format)
    : dir_(std::move(dir)), base_(std::move(base)), format_(std::move(format)) {
  check_series_format(format_);
  if (base_.empty()) fail("PvdSeries: empty base name");
  if (dir_.empty()) dir_ = ".";
}

std::string PvdSeries::pvd_path() const { return (fs::path(dir_) / (base_ + ".pvd")).string(); }

PvdSeries PvdSeries::resume(std::string dir, std::string base, std::string format) {
  PvdSeries s(std::move(dir), std::move(base), std::move(format));
  const std::string path = s.pvd_path();
  std::error_code ec;
  if (!fs::exists(path, ec)) return s;
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find("type=\"Collection\"") == std::string::npos)
    fail(path + " is not a VTK Collection file");
  size_t pos = 0;
  while ((pos = text.find("<DataSet", pos)) != std::string::npos) {
    const size_t end = text.find('>', pos);
    if (end == std::string::npos) fail(path + ": unterminated DataSet tag");
    const std::string tag = text.substr(pos, end - pos);
    std::string t, file;
    if (!xml_attr(tag, "timestep", t) || !xml_attr(tag, "file", file))
      fail(path + ": DataSet without timestep or file");
    Entry e;
    char* stop = nullptr;
    e.time = std::strtod(t.c_str(), &stop);
    if (stop == t.c_str()) fail(path + ": bad timestep '" + t + "'");
    e.file = file;
    s.entries_.push_back(std::move(e));
    pos = end;
  }
  return s;
}

std::string PvdSeries::next_frame() const {
  const fs::path sub = fs::path(dir_) / base_;
  std::error_code ec;
  fs::create_directories(sub, ec);
  if (ec) fail("cannot create directory " + sub.string() + ": " + ec.message());
  char name[64];
  std::snprintf(name, sizeof name, "_%06d.", frames());
  return base_ + "/" + base_ + name + format_;
}

std::string PvdSeries::add(double time, const PointCloud& cloud) {
  if (format_ == "vti")
    fail("PvdSeries " + pvd_path() + ": a \"vti\" series takes ImageGrid frames, not points");
  const std::string rel = next_frame();
  const std::string full = (fs::path(dir_) / rel).string();
  write_points(full, cloud, format_);
  entries_.push_back({time, rel});
  write_pvd();
  return full;
}

std::string PvdSeries::add_piece(double time, const PointCloud& piece, int rank, int pieces,
                                 bool index) {
  if (format_ == "vti") fail("PvdSeries " + pvd_path() + ": pieces are for point series");
  const std::string rel = next_frame();  // base/base_NNNNNN.<format>
  const std::string stem = rel.substr(0, rel.size() - format_.size() - 1);
  const auto piece_name = [&](int k) { return stem + "_p" + std::to_string(k) + "." + format_; };
  write_points((fs::path(dir_) / piece_name(rank)).string(), piece, format_);
  const std::string prel = stem + ".p" + format_;
  entries_.push_back({time, prel});
  if (!index) return prel;
  // The parallel index (VTK's PUnstructuredGrid / PPolyData): the arrays' names, types and
  // components, and the pieces relative to it.
  const bool vtu = format_ == "vtu";
  const std::string type = vtu ? "PUnstructuredGrid" : "PPolyData";
  std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"" + type +
                    "\" version=\"0.1\" byte_order=\"" +
                    (little_endian() ? "LittleEndian" : "BigEndian") + "\">\n  <" + type +
                    " GhostLevel=\"0\">\n    <PPointData>\n";
  for (const PointArray& a : piece.arrays)
    out += "      <PDataArray type=\"" + std::string(a.is_int ? "Int32" : "Float32") +
           "\" Name=\"" + xml_escape(a.name) + "\" NumberOfComponents=\"" +
           std::to_string(a.components) + "\"/>\n";
  out +=
      "    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float32\" "
      "NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  for (int k = 0; k < pieces; ++k)
    out +=
        "    <Piece Source=\"" + xml_escape(fs::path(piece_name(k)).filename().string()) + "\"/>\n";
  out += "  </" + type + ">\n</VTKFile>\n";
  write_file_atomic((fs::path(dir_) / prel).string(), out);
  write_pvd();
  return prel;
}

std::string PvdSeries::add(double time, const ImageGrid& g) {
  if (format_ != "vti")
    fail("PvdSeries " + pvd_path() + ": a \"" + format_ +
         "\" series takes PointCloud frames, not images");
  const std::string rel = next_frame();
  const std::string full = (fs::path(dir_) / rel).string();
  write_image(full, g);
  entries_.push_back({time, rel});
  write_pvd();
  return full;
}

void PvdSeries::truncate(int frames) {
  if (frames < 0) frames = 0;
  if (frames >= this->frames()) return;
  for (size_t i = static_cast<size_t>(frames); i < entries_.size(); ++i) {
    std::error_code ec;
    const fs::path f = fs::path(dir_) / entries_[i].file;
    fs::remove(f, ec);  // best effort
    const std::string ext = f.extension().string();
    if (ext == ".pvtu" || ext == ".pvtp") {  // and its pieces, of any rank count
      const std::string prefix = f.stem().string() + "_p";
      for (const auto& e : fs::directory_iterator(f.parent_path(), ec))
        if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
    }
  }
  entries_.resize(static_cast<size_t>(frames));
  write_pvd();
}

void PvdSeries::write_pvd() const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) fail("cannot create directory " + dir_ + ": " + ec.message());
  std::string out;
  out += "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
  out += little_endian() ? "LittleEndian" : "BigEndian";
  out += "\">\n  <Collection>\n";
  for (const Entry& e : entries_)
    out += "    <DataSet timestep=\"" + format_double(e.time) + "\" group=\"\" part=\"0\" file=\"" +
           xml_escape(e.file) + "\"/>\n";
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(pvd_path(), out);
}

}  // namespace ferro
