// ParaView output: VTU/VTP point and polyline files, VTI image files and PVD time series.
// With FERRO_HAVE_VTK the VTK library writes binary, zlib-compressed XML; without it (GPU build
// machine) a built-in writer produces the same XML format, binary, uncompressed.
#pragma once
#include <string>
#include <vector>

#include "io/point_data.h"

namespace ferro {

// Writes one point file. `format` is "vtu" (vtkUnstructuredGrid) or "vtp" (vtkPolyData). With
// empty cloud.line_offsets each point is one cell: VTK_VERTEX cells (vtu) or Verts (vtp);
// otherwise each polyline is one cell: VTK_POLY_LINE cells (vtu) or Lines, and no Verts (vtp).
// Writes to `path + ".tmp"` then renames, so a crash never leaves a half-written file under the
// final name. Throws std::runtime_error on failure or invalid input (array sizes, offsets).
void write_points(const std::string& path, const PointCloud& cloud, const std::string& format);

// Writes `bytes` to `path + ".tmp"` and renames it onto `path` (every ferro writer's way of never
// leaving a half-written file under the final name). Throws DiskFull or std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& bytes);

// The built-in writer behind write_points() when FERRO_HAVE_VTK is undefined: VTK XML,
// format="binary" (base64, UInt32 header), uncompressed. Always compiled, so it can be tested
// against the VTK reader. Same contract as write_points().
void write_points_builtin(const std::string& path, const PointCloud& cloud,
                          const std::string& format);

// Writes one VTK image data file (.vti) of g's point arrays, atomically like write_points().
// Throws std::runtime_error on failure or invalid input (dims < 1, spacing <= 0 or not finite,
// origin not finite, array sizes).
void write_image(const std::string& path, const ImageGrid& g);

// The built-in writer behind write_image() when FERRO_HAVE_VTK is undefined (always compiled;
// binary, uncompressed, like write_points_builtin()). Same contract as write_image().
void write_image_builtin(const std::string& path, const ImageGrid& g);

// A PVD series: DIR/<base>.pvd listing DIR/<base>/<base>_NNNNNN.<fmt> files.
// The .pvd is rewritten (atomically) after every frame, so it is valid whenever a run dies.
// `format` is "vtu" or "vtp" (frames are PointClouds) or "vti" (frames are ImageGrids).
class PvdSeries {
 public:
  PvdSeries(std::string dir, std::string base, std::string format);
  // A series that continues DIR/<base>.pvd (for restart): its entries are read back if the file
  // exists (an empty series otherwise). Throws std::runtime_error if it exists but cannot be read.
  static PvdSeries resume(std::string dir, std::string base, std::string format);
  // Writes the frame file and updates the .pvd. Returns the frame file's path. Throws
  // std::runtime_error if the frame does not match the format (a PointCloud for "vti", an
  // ImageGrid for "vtu"/"vtp").
  std::string add(double time, const PointCloud& cloud);
  std::string add(double time, const ImageGrid& g);
  // A frame written as pieces, one a rank (mpirun): this rank's piece goes to
  // DIR/<base>/<base>_NNNNNN_pK.<format>; with `index` (rank 0) also the parallel file
  // <base>_NNNNNN.p<format> (.pvtu or .pvtp) that lists pieces 0 .. pieces-1 with the arrays
  // of this piece, and the .pvd, which points to it. Every rank keeps the entry (frames()).
  std::string add_piece(double time, const PointCloud& piece, int rank, int pieces, bool index);
  int frames() const { return static_cast<int>(entries_.size()); }
  // Keeps the first `frames` entries (restart), deletes the dropped frames' files and rewrites
  // the .pvd; the next add() writes frame number `frames`. No-op if frames >= frames().
  void truncate(int frames);
  // Path of the .pvd file: DIR/<base>.pvd.
  std::string pvd_path() const;

 private:
  void write_pvd() const;
  // DIR/<base>/ created; returns the next frame's path relative to dir_.
  std::string next_frame() const;
  std::string dir_, base_, format_;
  struct Entry {
    double time;
    std::string file;  // relative to dir_
  };
  std::vector<Entry> entries_;
};

// Reads a VTU/VTP written above back (for tests). Requires FERRO_HAVE_VTK; throws otherwise.
// Polyline files (Lines in a vtp, VTK_POLY_LINE cells in a vtu) fill line_offsets; vertex files
// leave it empty, and so do files without cells (0 points): {0} reads back as {}.
PointCloud read_points(const std::string& path);

// Reads a VTI written above back (for tests). Requires FERRO_HAVE_VTK; throws otherwise.
ImageGrid read_image(const std::string& path);

}  // namespace ferro
