// Host-side data handed to writers: a point cloud (positions plus named per-point arrays,
// optionally grouped into polylines) and an image grid (point data on a regular grid).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ferro {

struct PointArray {
  std::string name;
  int components = 1;        // 1 (scalar) or 3 (vector)
  std::vector<float> f32;    // used when is_int == false, size n*components
  std::vector<int32_t> i32;  // used when is_int == true, size n*components
  bool is_int = false;
};

struct PointCloud {
  std::vector<float> xyz;          // 3n, metres
  std::vector<PointArray> arrays;  // each of n*components values
  // Cells. Empty: one vertex per point (particles). Otherwise L+1 non-decreasing offsets, the
  // first 0 and the last size(): the points form L polylines, line k being the points
  // [line_offsets[k], line_offsets[k+1]) in order. A line of one point is a valid 1-point
  // polyline; an empty line (two equal offsets) is kept as a 0-point polyline cell.
  std::vector<int64_t> line_offsets;
  // Non-empty: the points are the vertices of a triangle mesh, three indices per triangle
  // (written as Polys in .vtp, VTK_TRIANGLE cells in .vtu). Not together with line_offsets.
  std::vector<int32_t> triangles;
  size_t size() const { return xyz.size() / 3; }
  // Number of polylines (0 when the points are vertices).
  size_t lines() const { return line_offsets.empty() ? 0 : line_offsets.size() - 1; }
};

// Point data on a regular grid (VTK image data, .vti): dims[0]*dims[1]*dims[2] points at
// origin + (i,j,k)*spacing, x fastest: point (i,j,k) is index i + dims[0]*(j + dims[1]*k).
// Each array holds points()*components values.
struct ImageGrid {
  std::array<int, 3> dims{0, 0, 0};        // points per axis, each >= 1
  std::array<double, 3> origin{0, 0, 0};   // metres
  std::array<double, 3> spacing{1, 1, 1};  // metres, each > 0
  std::vector<PointArray> arrays;
  size_t points() const {
    return static_cast<size_t>(dims[0] < 0 ? 0 : dims[0]) *
           static_cast<size_t>(dims[1] < 0 ? 0 : dims[1]) *
           static_cast<size_t>(dims[2] < 0 ? 0 : dims[2]);
  }
};

}  // namespace ferro
