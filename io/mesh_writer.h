// The surface as a mesh sequence for Blender and Houdini (`[output] mesh`): one file a frame,
// DIR/mesh/surface_NNNNNN.<ply|obj>. PLY (binary little endian; Turk's format as Blender, Houdini
// and MeshLab read it): per vertex x y z, nx ny nz, then each of the cloud's other arrays as
// float properties (a vector array `v` as v_x v_y v_z, a scalar as its name with '|' dropped:
// `velocity_x`, `H`); faces as uchar count and int indices. OBJ: v, vn and f lines only (the
// format has no per-vertex attributes). Written to PATH.tmp and renamed, like write_points().
#pragma once
#include <string>

#include "io/point_data.h"

namespace ferro {

// `cloud` must be a triangle mesh (cloud.triangles non-empty or no points). Throws
// std::runtime_error on failure or invalid input (array sizes, indices out of range).
void write_ply(const std::string& path, const PointCloud& cloud);
void write_obj(const std::string& path, const PointCloud& cloud);

// A mesh series: DIR/mesh/surface_NNNNNN.<format>, frame k numbered k (as the .pvd series), and
// DIR/mesh/frames.txt listing each frame's time and file, rewritten after every frame.
class MeshSeries {
 public:
  MeshSeries(std::string dir, std::string format);  // "ply" or "obj"
  void add(double time, const PointCloud& cloud);
  // Keeps the first `frames` frames (a resumed run), deleting later files.
  void truncate(int frames);
  int frames() const { return int(times_.size()); }

 private:
  std::string dir_, format_;
  std::vector<double> times_;
  std::string file(int k) const;
  void write_index() const;
};

}  // namespace ferro
