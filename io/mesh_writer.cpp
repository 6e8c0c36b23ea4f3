#include "io/mesh_writer.h"

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/vtk_writer.h"

namespace fs = std::filesystem;

namespace ferro {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

void check_mesh(const PointCloud& c) {
  const size_t n = c.size();
  if (c.xyz.size() != 3 * n) fail("mesh: xyz size is not a multiple of 3");
  if (!c.line_offsets.empty()) fail("mesh: the cloud has polylines, not triangles");
  if (c.triangles.size() % 3) fail("mesh: triangle indices are not a multiple of 3");
  for (int32_t i : c.triangles)
    if (i < 0 || size_t(i) >= n) fail("mesh: triangle index out of range");
  for (const PointArray& a : c.arrays) {
    const size_t want = n * size_t(a.components);
    if ((a.is_int ? a.i32.size() : a.f32.size()) != want)
      fail("mesh: array '" + a.name + "' has the wrong size");
  }
}

// A PLY property name: letters, digits and '_' only ("|H|" -> "H").
std::string property_name(const std::string& s) {
  std::string o;
  for (char ch : s)
    if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') o += ch;
  return o.empty() ? "value" : o;
}

template <class T>
void put(std::string& b, T v) {  // little endian: every host ferro builds on (x86-64, aarch64)
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  b.append(raw, sizeof(T));
}

const PointArray* find_array(const PointCloud& c, const char* name) {
  for (const PointArray& a : c.arrays)
    if (a.name == name && a.components == 3 && !a.is_int) return &a;
  return nullptr;
}

}  // namespace

void write_ply(const std::string& path, const PointCloud& c) {
  check_mesh(c);
  const size_t n = c.size(), nt = c.triangles.size() / 3;
  const PointArray* normal = find_array(c, "normal");
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment ferro surface mesh (SI units: m, m/s, A/m)\n"
    << "element vertex " << n << "\n"
    << "property float x\nproperty float y\nproperty float z\n";
  if (normal) h << "property float nx\nproperty float ny\nproperty float nz\n";
  for (const PointArray& a : c.arrays) {
    if (&a == normal) continue;
    const std::string p = property_name(a.name);
    const char* type = a.is_int ? "int" : "float";
    if (a.components == 1)
      h << "property " << type << " " << p << "\n";
    else
      for (const char* ax : {"_x", "_y", "_z"}) h << "property " << type << " " << p << ax << "\n";
  }
  h << "element face " << nt << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string b = h.str();
  size_t per_vertex = 3 + (normal ? 3 : 0);
  for (const PointArray& a : c.arrays)
    if (&a != normal) per_vertex += size_t(a.components);
  b.reserve(b.size() + 4 * per_vertex * n + 13 * nt);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) put(b, c.xyz[3 * i + k]);
    if (normal)
      for (int k = 0; k < 3; ++k) put(b, normal->f32[3 * i + k]);
    for (const PointArray& a : c.arrays) {
      if (&a == normal) continue;
      for (int k = 0; k < a.components; ++k) {
        const size_t q = size_t(a.components) * i + size_t(k);
        if (a.is_int)
          put(b, a.i32[q]);
        else
          put(b, a.f32[q]);
      }
    }
  }
  for (size_t t = 0; t < nt; ++t) {
    put(b, uint8_t(3));
    for (int k = 0; k < 3; ++k) put(b, c.triangles[3 * t + k]);
  }
  write_file_atomic(path, b);
}

void write_obj(const std::string& path, const PointCloud& c) {
  check_mesh(c);
  const size_t n = c.size(), nt = c.triangles.size() / 3;
  const PointArray* normal = find_array(c, "normal");
  std::string b = "# ferro surface mesh (m)\n";
  b.reserve(64 * n + 32 * nt);
  char line[160];
  for (size_t i = 0; i < n; ++i) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", c.xyz[3 * i], c.xyz[3 * i + 1],
                  c.xyz[3 * i + 2]);
    b += line;
  }
  if (normal)
    for (size_t i = 0; i < n; ++i) {
      std::snprintf(line, sizeof line, "vn %.6g %.6g %.6g\n", normal->f32[3 * i],
                    normal->f32[3 * i + 1], normal->f32[3 * i + 2]);
      b += line;
    }
  for (size_t t = 0; t < nt; ++t) {  // OBJ indices start at 1
    const int a = c.triangles[3 * t] + 1, bb = c.triangles[3 * t + 1] + 1,
              cc = c.triangles[3 * t + 2] + 1;
    if (normal)
      std::snprintf(line, sizeof line, "f %d//%d %d//%d %d//%d\n", a, a, bb, bb, cc, cc);
    else
      std::snprintf(line, sizeof line, "f %d %d %d\n", a, bb, cc);
    b += line;
  }
  write_file_atomic(path, b);
}

MeshSeries::MeshSeries(std::string dir, std::string format)
    : dir_((fs::path(std::move(dir)) / "mesh").string()), format_(std::move(format)) {
  if (format_ != "ply" && format_ != "obj")
    fail("mesh format must be \"ply\" or \"obj\", got \"" + format_ + "\"");
  fs::create_directories(dir_);
}

std::string MeshSeries::file(int k) const {
  char name[64];
  std::snprintf(name, sizeof name, "surface_%06d.%s", k, format_.c_str());
  return (fs::path(dir_) / name).string();
}

void MeshSeries::write_index() const {
  std::ostringstream o;
  o.precision(17);
  o << "# frame time_s file\n";
  for (size_t k = 0; k < times_.size(); ++k)
    o << k << ' ' << times_[k] << ' ' << fs::path(file(int(k))).filename().string() << '\n';
  write_file_atomic((fs::path(dir_) / "frames.txt").string(), o.str());
}

void MeshSeries::add(double time, const PointCloud& cloud) {
  const std::string f = file(frames());
  if (format_ == "ply")
    write_ply(f, cloud);
  else
    write_obj(f, cloud);
  times_.push_back(time);
  write_index();
}

void MeshSeries::truncate(int frames) {
  // The index of an earlier session, if any, gives the times of the frames kept.
  std::ifstream in((fs::path(dir_) / "frames.txt").string());
  std::string line;
  std::vector<double> t;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream w(line);
    int k = 0;
    double time = 0;
    if (w >> k >> time) t.push_back(time);
  }
  if (int(t.size()) > frames) t.resize(size_t(frames));
  times_ = t;
  for (int k = frames;; ++k) {  // later frames of the run that died
    std::error_code ec;
    if (!fs::remove(file(k), ec)) break;
  }
  write_index();
}

}  // namespace ferro
