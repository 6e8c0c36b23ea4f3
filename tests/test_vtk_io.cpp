// Output writers: VTU/VTP (points, polylines) and VTI round trips (VTK and built-in writers), PVD
// series, run JSON.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "io/mesh_writer.h"
#include "io/point_data.h"
#include "io/run_json.h"
#include "io/vtk_writer.h"

namespace fs = std::filesystem;
using namespace ferro;

namespace {

fs::path process_dir() {
  return fs::temp_directory_path() / ("ferro_test_vtk_io_" + std::to_string(::getpid()));
}

// Removes this process's scratch files unless a test failed (then they are kept to look at).
class CleanUp : public ::testing::Environment {
 public:
  void TearDown() override {
    if (::testing::UnitTest::GetInstance()->failed_test_count() == 0) {
      std::error_code ec;
      fs::remove_all(process_dir(), ec);
    } else {
      std::printf("test_vtk_io: scratch files kept in %s\n", process_dir().c_str());
    }
  }
};
[[maybe_unused]] ::testing::Environment* const clean_up =
    ::testing::AddGlobalTestEnvironment(new CleanUp);

// A fresh directory per test (ctest runs tests in parallel processes).
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path d = process_dir() / (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

PointCloud random_cloud(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-2.f, 3.f);
  std::normal_distribution<float> val(0.f, 100.f);
  std::uniform_int_distribution<int32_t> ival(-1000000, 1000000);
  PointCloud c;
  c.xyz.resize(3 * n);
  for (float& x : c.xyz) x = pos(rng);
  PointArray rho{"density", 1, {}, {}, false};
  PointArray vel{"velocity", 3, {}, {}, false};
  PointArray id{"id", 1, {}, {}, true};
  for (size_t i = 0; i < n; ++i) {
    rho.f32.push_back(1000.f + val(rng));
    for (int k = 0; k < 3; ++k) vel.f32.push_back(val(rng) * 1e-3f);
    id.i32.push_back(ival(rng));
  }
  if (n > 0) {  // awkward values survive too
    rho.f32[0] = std::numeric_limits<float>::denorm_min();
    id.i32[0] = std::numeric_limits<int32_t>::min();
  }
  c.arrays = {rho, vel, id};
  return c;
}

void expect_same_arrays(const std::vector<PointArray>& want, const std::vector<PointArray>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (const PointArray& w : want) {
    const PointArray* g = nullptr;
    for (const PointArray& a : got)
      if (a.name == w.name) g = &a;
    ASSERT_NE(g, nullptr) << "array " << w.name << " missing";
    EXPECT_EQ(w.components, g->components) << w.name;
    ASSERT_EQ(w.is_int, g->is_int) << w.name;
    if (w.is_int) {
      ASSERT_EQ(w.i32.size(), g->i32.size()) << w.name;
      for (size_t i = 0; i < w.i32.size(); ++i) ASSERT_EQ(w.i32[i], g->i32[i]) << w.name << i;
    } else {
      ASSERT_EQ(w.f32.size(), g->f32.size()) << w.name;
      for (size_t i = 0; i < w.f32.size(); ++i) ASSERT_EQ(w.f32[i], g->f32[i]) << w.name << i;
    }
  }
}

void expect_same(const PointCloud& want, const PointCloud& got) {
  ASSERT_EQ(want.size(), got.size());
  ASSERT_EQ(want.xyz.size(), got.xyz.size());
  for (size_t i = 0; i < want.xyz.size(); ++i) ASSERT_EQ(want.xyz[i], got.xyz[i]) << "xyz " << i;
  EXPECT_EQ(want.line_offsets, got.line_offsets);
  expect_same_arrays(want.arrays, got.arrays);
}

// Polylines of the given lengths (0: an empty line) over random_cloud() points and arrays.
PointCloud line_cloud(const std::vector<int>& lengths, unsigned seed) {
  std::vector<int64_t> offsets{0};
  for (int len : lengths) offsets.push_back(offsets.back() + len);
  PointCloud c = random_cloud(static_cast<size_t>(offsets.back()), seed);
  c.line_offsets = offsets;
  return c;
}

// Lines of every awkward length: long, 1 point, empty (also first and last), 2 points.
const std::vector<int> kLineLengths = {0, 7, 1, 0, 12, 2, 18, 0};

// A field on a dims grid: "B" (vector), "B_magnitude" (scalar), "index" (int) and "position",
// the coordinates of each point (x fastest), so a reader can check the layout.
ImageGrid sample_image(std::array<int, 3> dims, unsigned seed) {
  ImageGrid g;
  g.dims = dims;
  g.origin = {-0.1, 0.25, 1.0 / 3.0};
  g.spacing = {0.01, 0.02, 0.1 / 3.0};
  std::mt19937 rng(seed);
  std::normal_distribution<float> val(0.f, 1e-3f);
  PointArray b{"B", 3, {}, {}, false};
  PointArray mag{"B_magnitude", 1, {}, {}, false};
  PointArray index{"index", 1, {}, {}, true};
  PointArray pos{"position", 3, {}, {}, false};
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) {
        float m = 0.f;
        for (int c = 0; c < 3; ++c) {
          b.f32.push_back(val(rng));
          m += b.f32.back() * b.f32.back();
        }
        mag.f32.push_back(std::sqrt(m));
        index.i32.push_back(static_cast<int32_t>(index.i32.size()));
        const int ijk[3] = {i, j, k};
        for (int c = 0; c < 3; ++c)
          pos.f32.push_back(static_cast<float>(g.origin[c] + ijk[c] * g.spacing[c]));
      }
  g.arrays = {b, mag, index, pos};
  return g;
}

void expect_same(const ImageGrid& want, const ImageGrid& got) {
  EXPECT_EQ(want.dims, got.dims);
  EXPECT_EQ(want.origin, got.origin);  // doubles written round-trip exactly
  EXPECT_EQ(want.spacing, got.spacing);
  expect_same_arrays(want.arrays, got.arrays);
}

// Expects f() to throw std::runtime_error whose message contains `part`.
template <typename F>
void expect_error(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one mentioning '" << part << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

#ifdef FERRO_HAVE_VTK
constexpr bool kHaveVtk = true;
#else
constexpr bool kHaveVtk = false;
#endif

#define SKIP_WITHOUT_VTK() \
  if (!kHaveVtk) GTEST_SKIP() << "built without VTK: read_points() unavailable"

struct Frame {
  double time;
  std::string file;
};

// The DataSet entries of a .pvd, checked for the Collection structure.
std::vector<Frame> parse_pvd(const fs::path& pvd) {
  const std::string text = slurp(pvd);
  EXPECT_NE(text.find("<?xml"), std::string::npos);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("<Collection>"), std::string::npos);
  EXPECT_NE(text.find("</Collection>"), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
  std::vector<Frame> frames;
  const std::regex ds("<DataSet\\s+timestep=\"([^\"]*)\"[^>]*\\sfile=\"([^\"]*)\"\\s*/>");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), ds); it != std::sregex_iterator();
       ++it)
    frames.push_back({std::stod((*it)[1]), (*it)[2]});
  return frames;
}

bool on_path(const char* prog) {
  const std::string cmd = std::string("command -v ") + prog + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

// ---- write_points / read_points ----

class PointsRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(PointsRoundTrip, VtkWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const PointCloud c = random_cloud(1234, 7);
  const std::string path = (d / ("p." + GetParam())).string();
  write_points(path, c, GetParam());
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const std::string text = slurp(path);
  EXPECT_NE(text.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(text.find("<AppendedData encoding=\"raw\">"), std::string::npos);
  expect_same(c, read_points(path));
}

TEST_P(PointsRoundTrip, BuiltinWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const PointCloud c = random_cloud(1001, 11);  // 1001: base64 padding on odd byte counts
  const std::string path = (d / ("p." + GetParam())).string();
  write_points_builtin(path, c, GetParam());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  expect_same(c, read_points(path));
}

TEST_P(PointsRoundTrip, EmptyCloud) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  PointCloud c;
  c.arrays = {{"density", 1, {}, {}, false}, {"id", 1, {}, {}, true}};
  const std::string a = (d / ("vtk." + GetParam())).string();
  const std::string b = (d / ("builtin." + GetParam())).string();
  write_points(a, c, GetParam());
  write_points_builtin(b, c, GetParam());
  EXPECT_EQ(read_points(a).size(), 0u);
  EXPECT_EQ(read_points(b).size(), 0u);
}

TEST_P(PointsRoundTrip, BuiltinXmlStructure) {  // runs without VTK too (GPU build machine)
  const fs::path d = test_dir();
  const PointCloud c = random_cloud(5, 3);
  const std::string path = (d / ("p." + GetParam())).string();
  write_points_builtin(path, c, GetParam());
  const std::string text = slurp(path);
  const bool vtu = GetParam() == "vtu";
  EXPECT_NE(text.find(vtu ? "<VTKFile type=\"UnstructuredGrid\"" : "<VTKFile type=\"PolyData\""),
            std::string::npos);
  EXPECT_NE(text.find("header_type=\"UInt32\""), std::string::npos);
  EXPECT_NE(text.find(vtu ? "NumberOfCells=\"5\"" : "NumberOfVerts=\"5\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"velocity\" NumberOfComponents=\"3\" format=\"binary\""),
            std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"Int32\" Name=\"id\" format=\"binary\">"),
            std::string::npos);
  if (vtu) {
    EXPECT_NE(text.find("Name=\"types\""), std::string::npos);
    // 5 points -> "types" is 4 header bytes + 5 bytes of 1: base64 "BQAAAAEBAQEB".
    EXPECT_NE(text.find("BQAAAAEBAQEB"), std::string::npos);
  }
  EXPECT_EQ(text.find("appended"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Formats, PointsRoundTrip, ::testing::Values("vtu", "vtp"));

// ---- polylines (PointCloud::line_offsets) ----

class LinesRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(LinesRoundTrip, VtkWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const PointCloud c = line_cloud(kLineLengths, 17);
  const std::string path = (d / ("l." + GetParam())).string();
  write_points(path, c, GetParam());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  expect_same(c, read_points(path));  // read_points() throws if a vtp also has Verts
}

TEST_P(LinesRoundTrip, BuiltinWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const PointCloud c = line_cloud(kLineLengths, 19);
  const std::string path = (d / ("l." + GetParam())).string();
  write_points_builtin(path, c, GetParam());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  expect_same(c, read_points(path));
}

TEST_P(LinesRoundTrip, EdgeCases) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const std::vector<std::vector<int>> cases = {
      {333},           // one line of all points
      {1, 1, 1, 1},    // 1-point lines only
      {0},             // one empty line, no points
      {0, 0, 0},       // empty lines only
      {5, 0, 0, 0, 1}  // a run of empty lines
  };
  int i = 0;
  for (const std::vector<int>& lengths : cases) {
    const PointCloud c = line_cloud(lengths, 30 + i);
    const std::string a = (d / ("vtk" + std::to_string(i) + "." + GetParam())).string();
    const std::string b = (d / ("builtin" + std::to_string(i) + "." + GetParam())).string();
    write_points(a, c, GetParam());
    write_points_builtin(b, c, GetParam());
    SCOPED_TRACE("case " + std::to_string(i));
    expect_same(c, read_points(a));
    expect_same(c, read_points(b));
    ++i;
  }
  // No lines at all ({0}, 0 points) is a file without cells: reads back as a vertex cloud.
  PointCloud none;
  none.line_offsets = {0};
  const std::string path = (d / ("none." + GetParam())).string();
  write_points(path, none, GetParam());
  EXPECT_EQ(read_points(path).size(), 0u);
  EXPECT_TRUE(read_points(path).line_offsets.empty());
  write_points_builtin(path, none, GetParam());
  EXPECT_EQ(read_points(path).size(), 0u);
}

TEST_P(LinesRoundTrip, BuiltinXmlStructure) {  // runs without VTK too (GPU build machine)
  const fs::path d = test_dir();
  const PointCloud c = line_cloud({2, 0, 3}, 3);
  const std::string path = (d / ("l." + GetParam())).string();
  write_points_builtin(path, c, GetParam());
  const std::string text = slurp(path);
  // offsets [2, 2, 5]: 12 header bytes + 3 Int32.
  EXPECT_NE(text.find("DAAAAAIAAAACAAAABQAAAA=="), std::string::npos);
  if (GetParam() == "vtu") {
    EXPECT_NE(text.find("NumberOfPoints=\"5\" NumberOfCells=\"3\""), std::string::npos);
    // "types": 4 header bytes + 3 bytes of VTK_POLY_LINE (4).
    EXPECT_NE(text.find("AwAAAAQEBA=="), std::string::npos);
  } else {
    EXPECT_NE(text.find("NumberOfVerts=\"0\" NumberOfLines=\"3\""), std::string::npos);
    EXPECT_NE(text.find("<Lines>"), std::string::npos);
    EXPECT_EQ(text.find("<Verts>"), std::string::npos);
  }
}

TEST_P(LinesRoundTrip, Series) {
  const fs::path d = test_dir();
  PvdSeries s(d.string(), "lines", GetParam());
  std::vector<PointCloud> clouds = {line_cloud(kLineLengths, 1), line_cloud({3, 4}, 2)};
  for (size_t i = 0; i < clouds.size(); ++i) s.add(0.5 * i, clouds[i]);
  const std::vector<Frame> frames = parse_pvd(d / "lines.pvd");
  ASSERT_EQ(frames.size(), 2u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].file, "lines/lines_00000" + std::to_string(i) + "." + GetParam());
    if (kHaveVtk) expect_same(clouds[i], read_points((d / frames[i].file).string()));
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, LinesRoundTrip, ::testing::Values("vtu", "vtp"));

TEST(WritePoints, RejectsBadLineOffsets) {
  const fs::path d = test_dir();
  const PointCloud good = line_cloud({3, 4, 5}, 1);  // 12 points
  const std::vector<std::pair<std::vector<int64_t>, std::string>> cases = {
      {{1, 12}, "line_offsets[0] is 1, must be 0"},
      {{-1, 12}, "line_offsets[0] is -1"},
      {{0, 5, 3, 12}, "line_offsets decrease at index 2 (5 then 3)"},
      {{0, -2, 12}, "line_offsets decrease at index 1"},
      {{0, 11}, "line_offsets end at 11, must end at the number of points (12)"},
      {{0, 13}, "line_offsets end at 13"},
      {{0, 6, 13, 12}, "decrease at index 3"},
      {{0}, "line_offsets end at 0"},
  };
  for (const std::string fmt : {"vtu", "vtp"}) {
    const std::string path = (d / ("bad." + fmt)).string();
    for (const auto& [offsets, message] : cases) {
      PointCloud c = good;
      c.line_offsets = offsets;
      SCOPED_TRACE(fmt + ": " + message);
      expect_error([&] { write_points(path, c, fmt); }, message);
      expect_error([&] { write_points_builtin(path, c, fmt); }, message);
      expect_error([&] { PvdSeries(d.string(), "s", fmt).add(0.0, c); }, message);
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(path + ".tmp"));
  }
}

// ---- write_image / read_image ----

TEST(ImageRoundTrip, VtkWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const ImageGrid g = sample_image({5, 4, 3}, 1);
  const std::string path = (d / "f.vti").string();
  write_image(path, g);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const std::string text = slurp(path);
  EXPECT_NE(text.find("<VTKFile type=\"ImageData\""), std::string::npos);
  EXPECT_NE(text.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  expect_same(g, read_image(path));
}

TEST(ImageRoundTrip, BuiltinWriter) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  const ImageGrid g = sample_image({5, 4, 3}, 2);
  const std::string path = (d / "f.vti").string();
  write_image_builtin(path, g);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  expect_same(g, read_image(path));
}

TEST(ImageRoundTrip, FlatAndSinglePoint) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  int i = 0;
  for (std::array<int, 3> dims : {std::array<int, 3>{7, 9, 1}, std::array<int, 3>{1, 1, 1},
                                  std::array<int, 3>{1, 6, 1}, std::array<int, 3>{33, 17, 11}}) {
    ImageGrid g = sample_image(dims, 10 + i);
    g.origin = {1e-9, -123.456, 6.02214076e23};
    g.spacing = {1e-7, 0.1, 3.0};
    SCOPED_TRACE("dims " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                 std::to_string(dims[2]));
    const std::string a = (d / ("vtk" + std::to_string(i) + ".vti")).string();
    const std::string b = (d / ("builtin" + std::to_string(i) + ".vti")).string();
    write_image(a, g);
    write_image_builtin(b, g);
    expect_same(g, read_image(a));
    expect_same(g, read_image(b));
    ++i;
  }
}

TEST(ImageRoundTrip, BuiltinXmlStructure) {  // runs without VTK too
  const fs::path d = test_dir();
  const std::string path = (d / "f.vti").string();
  write_image_builtin(path, sample_image({5, 4, 3}, 3));
  const std::string text = slurp(path);
  EXPECT_NE(text.find("<VTKFile type=\"ImageData\" version=\"1.0\""), std::string::npos);
  EXPECT_NE(text.find("header_type=\"UInt32\""), std::string::npos);
  EXPECT_NE(text.find("<ImageData WholeExtent=\"0 4 0 3 0 2\" Origin=\"-0.1 0.25 "
                      "0.3333333333333333\" Spacing=\"0.01 0.02 0.03333333333333333\""),
            std::string::npos);
  EXPECT_NE(text.find("<Piece Extent=\"0 4 0 3 0 2\">"), std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"Float32\" Name=\"B\" NumberOfComponents=\"3\""),
            std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"Int32\" Name=\"index\" format=\"binary\">"),
            std::string::npos);
  EXPECT_EQ(text.find("appended"), std::string::npos);
}

TEST(WriteImage, RejectsBadInput) {
  const fs::path d = test_dir();
  const std::string path = (d / "bad.vti").string();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::function<void(ImageGrid&)> spoil;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](ImageGrid& g) { g.dims[1] = 0; }, "dims[y] is 0, must be >= 1"},
      {[](ImageGrid& g) { g.dims[2] = -3; }, "dims[z] is -3"},
      {[](ImageGrid& g) { g.spacing[0] = 0; }, "spacing[x] is 0, must be finite and > 0"},
      {[](ImageGrid& g) { g.spacing[2] = -0.5; }, "spacing[z] is -0.5"},
      {[&](ImageGrid& g) { g.spacing[1] = nan; }, "spacing[y]"},
      {[&](ImageGrid& g) { g.origin[0] = inf; }, "origin[x] is inf, must be finite"},
      {[&](ImageGrid& g) { g.origin[2] = nan; }, "origin[z]"},
      {[](ImageGrid& g) { g.arrays[0].f32.pop_back(); }, "array 'B' has 179 values, expected 180"},
      {[](ImageGrid& g) { g.arrays[2].i32.push_back(1); }, "array 'index' has 61 values"},
      {[](ImageGrid& g) { g.arrays[1].name.clear(); }, "an array has no name"},
      {[](ImageGrid& g) {
         g.dims = {100000, 100000, 100000};
       },
       "too many points"},
  };
  for (const Case& c : cases) {
    ImageGrid g = sample_image({5, 4, 3}, 4);
    c.spoil(g);
    SCOPED_TRACE(c.message);
    expect_error([&] { write_image(path, g); }, c.message);
    expect_error([&] { write_image_builtin(path, g); }, c.message);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  expect_error(
      [&] {
        write_image((d / "no/such/dir/x.vti").string(), sample_image({2, 2, 2}, 1));
      },
      "cannot open");
  expect_error(
      [&] {
        write_image_builtin((d / "no/such/dir/x.vti").string(), sample_image({2, 2, 2}, 1));
      },
      "cannot open");
}

TEST(ReadImage, ThrowsOnMissingOrBadFile) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  EXPECT_THROW(read_image((d / "missing.vti").string()), std::runtime_error);
  std::ofstream((d / "junk.vti").string()) << "not xml";
  EXPECT_THROW(read_image((d / "junk.vti").string()), std::runtime_error);
  write_points((d / "p.vtu").string(), random_cloud(10, 1), "vtu");
  EXPECT_THROW(read_image((d / "p.vtu").string()), std::runtime_error);
}

TEST(WritePoints, RejectsBadInput) {
  const fs::path d = test_dir();
  PointCloud c = random_cloud(10, 1);
  const std::string path = (d / "bad.vtu").string();
  EXPECT_THROW(write_points(path, c, "vtk"), std::runtime_error);
  EXPECT_THROW(write_points_builtin(path, c, "xyz"), std::runtime_error);
  c.arrays[1].f32.pop_back();
  EXPECT_THROW(write_points(path, c, "vtu"), std::runtime_error);
  EXPECT_THROW(write_points_builtin(path, c, "vtu"), std::runtime_error);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const PointCloud ok = random_cloud(10, 1);
  EXPECT_THROW(write_points((d / "no/such/dir/x.vtu").string(), ok, "vtu"), std::runtime_error);
  EXPECT_THROW(write_points_builtin((d / "no/such/dir/x.vtp").string(), ok, "vtp"),
               std::runtime_error);
}

TEST(WritePoints, ReplacesExistingFile) {
  const fs::path d = test_dir();
  const std::string path = (d / "p.vtu").string();
  write_points(path, random_cloud(100, 1), "vtu");
  const PointCloud c = random_cloud(50, 2);
  write_points(path, c, "vtu");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  if (kHaveVtk) expect_same(c, read_points(path));
}

TEST(ReadPoints, ThrowsOnMissingOrBadFile) {
  SKIP_WITHOUT_VTK();
  const fs::path d = test_dir();
  EXPECT_THROW(read_points((d / "missing.vtu").string()), std::runtime_error);
  std::ofstream((d / "junk.vtu").string()) << "not xml";
  EXPECT_THROW(read_points((d / "junk.vtu").string()), std::runtime_error);
  EXPECT_THROW(read_points((d / "x.txt").string()), std::runtime_error);
}

// ---- PvdSeries ----

TEST(PvdSeries, ThreeFrames) {
  const fs::path d = test_dir();
  PvdSeries s(d.string(), "particles", "vtu");
  const double times[3] = {0.0, 0.1, 1.0 / 3.0};
  std::vector<PointCloud> clouds;
  for (int i = 0; i < 3; ++i) {
    clouds.push_back(random_cloud(100 + i, 20 + i));
    const std::string f = s.add(times[i], clouds.back());
    EXPECT_EQ(fs::path(f), d / "particles" / ("particles_00000" + std::to_string(i) + ".vtu"));
    EXPECT_TRUE(fs::exists(f));
    EXPECT_EQ(s.frames(), i + 1);
    EXPECT_EQ(parse_pvd(d / "particles.pvd").size(), static_cast<size_t>(i + 1));
  }
  EXPECT_EQ(fs::path(s.pvd_path()), d / "particles.pvd");
  EXPECT_FALSE(fs::exists(d / "particles.pvd.tmp"));
  const std::vector<Frame> frames = parse_pvd(d / "particles.pvd");
  ASSERT_EQ(frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(frames[i].time, times[i]);  // times are written round-trip exactly
    EXPECT_EQ(frames[i].file, "particles/particles_00000" + std::to_string(i) + ".vtu");
    EXPECT_TRUE(fs::path(frames[i].file).is_relative());
    EXPECT_TRUE(fs::exists(d / frames[i].file));
    if (kHaveVtk) expect_same(clouds[i], read_points((d / frames[i].file).string()));
  }
  EXPECT_NE(slurp(d / "particles.pvd").find("timestep=\"0.1\""), std::string::npos);
}

TEST(PvdSeries, TruncateAndResume) {
  const fs::path d = test_dir();
  {
    PvdSeries s(d.string(), "fluid", "vtp");
    for (int i = 0; i < 4; ++i) s.add(0.5 * i, random_cloud(10, i));
    s.truncate(2);
    EXPECT_EQ(s.frames(), 2);
    EXPECT_EQ(parse_pvd(d / "fluid.pvd").size(), 2u);
    EXPECT_TRUE(fs::exists(d / "fluid/fluid_000001.vtp"));
    EXPECT_FALSE(fs::exists(d / "fluid/fluid_000002.vtp"));
    EXPECT_FALSE(fs::exists(d / "fluid/fluid_000003.vtp"));
    s.truncate(5);  // no-op
    EXPECT_EQ(s.frames(), 2);
  }
  PvdSeries r = PvdSeries::resume(d.string(), "fluid", "vtp");
  EXPECT_EQ(r.frames(), 2);
  r.truncate(1);
  EXPECT_EQ(fs::path(r.add(0.75, random_cloud(10, 9))), d / "fluid" / "fluid_000001.vtp");
  const std::vector<Frame> frames = parse_pvd(d / "fluid.pvd");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].time, 0.0);
  EXPECT_EQ(frames[1].time, 0.75);
  EXPECT_EQ(PvdSeries::resume(d.string(), "nothing", "vtu").frames(), 0);
}

TEST(PvdSeries, ImageFrames) {
  const fs::path d = test_dir();
  PvdSeries s(d.string(), "field", "vti");
  std::vector<ImageGrid> grids;
  for (int i = 0; i < 3; ++i) {
    grids.push_back(sample_image({4 + i, 3, 2}, 40 + i));
    const std::string f = s.add(0.25 * i, grids.back());
    EXPECT_EQ(fs::path(f), d / "field" / ("field_00000" + std::to_string(i) + ".vti"));
    EXPECT_EQ(s.frames(), i + 1);
  }
  const std::vector<Frame> frames = parse_pvd(d / "field.pvd");
  ASSERT_EQ(frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(frames[i].time, 0.25 * i);
    EXPECT_EQ(frames[i].file, "field/field_00000" + std::to_string(i) + ".vti");
    EXPECT_TRUE(fs::exists(d / frames[i].file));
    if (kHaveVtk) expect_same(grids[i], read_image((d / frames[i].file).string()));
  }
  // Frames of the other kind are refused, and nothing is added.
  expect_error([&] { s.add(1.0, random_cloud(5, 1)); }, "takes ImageGrid frames");
  PvdSeries points(d.string(), "particles", "vtu");
  expect_error([&] { points.add(0.0, grids[0]); }, "takes PointCloud frames");
  EXPECT_EQ(s.frames(), 3);
  EXPECT_EQ(points.frames(), 0);
  EXPECT_FALSE(fs::exists(d / "particles.pvd"));
  // write_points() still takes only vtu/vtp; a series only vtu/vtp/vti.
  EXPECT_THROW(write_points((d / "x.vti").string(), random_cloud(5, 1), "vti"), std::runtime_error);
  EXPECT_THROW(PvdSeries(d.string(), "x", "vtk"), std::runtime_error);
  // Resume and truncate work as for point series.
  PvdSeries r = PvdSeries::resume(d.string(), "field", "vti");
  EXPECT_EQ(r.frames(), 3);
  r.truncate(2);
  EXPECT_FALSE(fs::exists(d / "field/field_000002.vti"));
  EXPECT_EQ(fs::path(r.add(0.6, grids[0])), d / "field" / "field_000002.vti");
  EXPECT_EQ(parse_pvd(d / "field.pvd").size(), 3u);
}

// Input of the CTest paraview_loads_lines (tests/cli/CMakeLists.txt, which states the line
// lengths and grid dims below to pv_load_lines.py: change them together). With
// FERRO_PV_LINES_DIR set, writes into that directory (removed first) and keeps the files.
TEST(ParaViewInputs, LinesAndImages) {
  const char* env = std::getenv("FERRO_PV_LINES_DIR");
  fs::path d;
  if (env && *env) {
    d = env;
    fs::remove_all(d);
    fs::create_directories(d);
  } else {
    d = test_dir();
  }
  const PointCloud lines = line_cloud(kLineLengths, 5);  // 8 lines, 40 points
  const ImageGrid image = sample_image({6, 5, 4}, 5);
  write_points((d / "lines_vtk.vtp").string(), lines, "vtp");
  write_points((d / "lines_vtk.vtu").string(), lines, "vtu");
  write_points_builtin((d / "lines_builtin.vtp").string(), lines, "vtp");
  write_points_builtin((d / "lines_builtin.vtu").string(), lines, "vtu");
  write_image((d / "image_vtk.vti").string(), image);
  write_image_builtin((d / "image_builtin.vti").string(), image);
  PvdSeries series(d.string(), "field", "vti");
  series.add(0.0, image);
  series.add(0.5, image);
  EXPECT_EQ(parse_pvd(series.pvd_path()).size(), 2u);
  if (kHaveVtk) {
    for (const char* f :
         {"lines_vtk.vtp", "lines_vtk.vtu", "lines_builtin.vtp", "lines_builtin.vtu"})
      expect_same(lines, read_points((d / f).string()));
    for (const char* f : {"image_vtk.vti", "image_builtin.vti"})
      expect_same(image, read_image((d / f).string()));
  }
}

// ParaView itself opens built-in writer output (the GPU machine's format). Needs pvbatch.
TEST(BuiltinWriter, ParaViewLoads) {
  if (!on_path("pvbatch") || !on_path("xvfb-run")) GTEST_SKIP() << "pvbatch/xvfb-run not found";
  const fs::path d = test_dir();
  const PointCloud c = random_cloud(200, 5);
  write_points_builtin((d / "b.vtu").string(), c, "vtu");
  write_points_builtin((d / "b.vtp").string(), c, "vtp");
  const std::string script = std::string(FERRO_SOURCE_DIR) + "/tests/cli/pv_load.py";
  const std::string log = (d / "pvbatch.log").string();
  auto pv = [&](const char* f) {
    return "pvbatch " + script + " " + (d / f).string() + " --arrays density,velocity,id --png " +
           (d / (std::string(f) + ".png")).string();
  };
  // One X server for both (24-bit: GLX needs true colour; -noreset: see paraview_loads.sh); a
  // random start display lowers the chance that concurrent tests race for one.
  const std::string cmd =
      "xvfb-run -a -n $((100 + $$ % 800)) -s '-screen 0 1024x768x24 -noreset' sh -c '" +
      pv("b.vtu") + " && " + pv("b.vtp") + "' >" + log + " 2>&1";
  int rc = std::system(cmd.c_str());
  if (rc != 0 && !(WIFEXITED(rc) && WEXITSTATUS(rc) == 1)) rc = std::system(cmd.c_str());  // crash
  EXPECT_EQ(rc, 0) << cmd << "\n" << slurp(log);
  for (const char* png : {"b.vtu.png", "b.vtp.png"})
    EXPECT_TRUE(fs::exists(d / png) && fs::file_size(d / png) > 0) << png;
}

// ---- JSON ----

TEST(RunJson, Escaping) {
  EXPECT_EQ(Json("a\"b\\c/d").dump(), R"("a\"b\\c/d")");
  EXPECT_EQ(Json("\n\r\t\b\f").dump(), R"("\n\r\t\b\f")");
  EXPECT_EQ(Json(std::string("x\x01y\x1f", 4)).dump(), R"("x\u0001y\u001f")");
  EXPECT_EQ(Json(std::string("nul\0z", 5)).dump(), R"("nul\u0000z")");
  EXPECT_EQ(Json("grüße µm²").dump(), "\"grüße µm²\"");  // UTF-8 passes through
  Json o = Json::object();
  o.set("ke\"y", 1);
  EXPECT_EQ(o.dump(-1), R"({"ke\"y":1})");
}

TEST(RunJson, Numbers) {
  EXPECT_EQ(Json(0.1).dump(), "0.1");
  EXPECT_EQ(Json(1.0).dump(), "1.0");
  EXPECT_EQ(Json(-2.5e-7).dump(), "-2.5e-07");
  EXPECT_EQ(Json(1e300).dump(), "1e+300");
  EXPECT_EQ(Json(1.0 / 3.0).dump(), "0.3333333333333333");
  EXPECT_EQ(Json(std::numeric_limits<double>::quiet_NaN()).dump(), "null");
  EXPECT_EQ(Json(std::numeric_limits<double>::infinity()).dump(), "null");
  EXPECT_EQ(Json(-std::numeric_limits<double>::infinity()).dump(), "null");
  EXPECT_EQ(Json(3.0f).dump(), "3.0");
  EXPECT_EQ(Json(42).dump(), "42");
  EXPECT_EQ(Json(std::numeric_limits<int64_t>::min()).dump(), "-9223372036854775808");
  EXPECT_EQ(Json(size_t{7}).dump(), "7");
  EXPECT_EQ(Json(true).dump(), "true");
  EXPECT_EQ(Json().dump(), "null");
  for (double v : {0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, -123.456, 9.81}) {
    const std::string s = Json(v).dump();
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
}

TEST(RunJson, PrettyAndCompact) {
  Json j = Json::object();
  j["name"] = "dam_break";
  j["steps"] = int64_t{120};
  j["dt"] = 0.001;
  j["ok"] = false;
  j["none"] = nullptr;
  j["fields"] = Json(std::vector<std::string>{"velocity", "density"});
  j["empty"] = Json::array();
  j["nested"] = Json::object().set("a", Json::array({1, 2.5, "x"})).set("b", Json::object());
  j["name"] = "renamed";  // replaces in place, order kept
  EXPECT_EQ(j.size(), 8u);
  ASSERT_NE(j.find("dt"), nullptr);
  EXPECT_EQ(j.find("dt")->as_number(), 0.001);
  EXPECT_EQ(j.find("missing"), nullptr);
  EXPECT_EQ(j.dump(-1),
            R"({"name":"renamed","steps":120,"dt":0.001,"ok":false,"none":null,)"
            R"("fields":["velocity","density"],"empty":[],"nested":{"a":[1,2.5,"x"],"b":{}}})");
  EXPECT_EQ(j.dump(),
            "{\n"
            "  \"name\": \"renamed\",\n"
            "  \"steps\": 120,\n"
            "  \"dt\": 0.001,\n"
            "  \"ok\": false,\n"
            "  \"none\": null,\n"
            "  \"fields\": [\n"
            "    \"velocity\",\n"
            "    \"density\"\n"
            "  ],\n"
            "  \"empty\": [],\n"
            "  \"nested\": {\n"
            "    \"a\": [\n"
            "      1,\n"
            "      2.5,\n"
            "      \"x\"\n"
            "    ],\n"
            "    \"b\": {}\n"
            "  }\n"
            "}");
}

TEST(RunJson, WriteFileAtomically) {
  const fs::path d = test_dir();
  const fs::path p = d / "run.json";
  write_json_file(p.string(), Json::object().set("a", 1));
  write_json_file(p.string(), Json::object().set("b", 2));
  EXPECT_EQ(slurp(p), "{\n  \"b\": 2\n}\n");
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
  EXPECT_THROW(write_json_file((d / "no/dir/run.json").string(), Json()), std::runtime_error);
}

// ---- the mesh export (io/mesh_writer.h) ----

namespace {
// A minimal PLY reader written from the format's specification (Turk 1994: a text header of
// `element` and `property` lines, then the binary body in their order), not from the writer.
struct Ply {
  std::vector<std::string> props;       // vertex properties, in order
  std::vector<std::vector<float>> col;  // per property, one value per vertex
  std::vector<std::array<int32_t, 3>> faces;
};
Ply read_ply(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  size_t nv = 0, nf = 0;
  std::string element;
  Ply r;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream w(line);
    std::string kw;
    w >> kw;
    if (kw == "format") {
      std::string f;
      w >> f;
      EXPECT_EQ(f, "binary_little_endian");
    } else if (kw == "element") {
      size_t n = 0;
      w >> element >> n;
      (element == "vertex" ? nv : nf) = n;
    } else if (kw == "property" && element == "vertex") {
      std::string type, name;
      w >> type >> name;
      EXPECT_EQ(type, "float") << name;
      r.props.push_back(name);
    } else if (kw == "property" && element == "face") {
      EXPECT_EQ(line, "property list uchar int vertex_indices");
    }
  }
  r.col.assign(r.props.size(), std::vector<float>(nv));
  for (size_t i = 0; i < nv; ++i)
    for (size_t k = 0; k < r.props.size(); ++k) in.read(reinterpret_cast<char*>(&r.col[k][i]), 4);
  for (size_t t = 0; t < nf; ++t) {
    unsigned char count = 0;
    in.read(reinterpret_cast<char*>(&count), 1);
    EXPECT_EQ(count, 3);
    std::array<int32_t, 3> f{};
    in.read(reinterpret_cast<char*>(f.data()), 12);
    r.faces.push_back(f);
  }
  EXPECT_TRUE(in.good());
  in.peek();
  EXPECT_TRUE(in.eof()) << "bytes after the last face";
  return r;
}

// A tetrahedron's surface with a normal, a vector and a scalar array.
PointCloud tetra() {
  PointCloud c;
  c.xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  c.arrays.push_back(
      {"normal", 3, {0, 0, -1, 0, -1, 0, -1, 0, 0, 0.57735f, 0.57735f, 0.57735f}, {}, false});
  c.arrays.push_back({"velocity", 3, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, {}, false});
  c.arrays.push_back({"|H|", 1, {100, 200, 300, 400}, {}, false});
  return c;
}
}  // namespace

TEST(MeshWriter, PlyCarriesPositionsNormalsEveryArrayAndFaces) {
  const fs::path f = test_dir() / "t.ply";
  const PointCloud c = tetra();
  write_ply(f.string(), c);
  const Ply r = read_ply(f);
  const std::vector<std::string> want = {"x",  "y",          "z",          "nx",         "ny",
                                         "nz", "velocity_x", "velocity_y", "velocity_z", "H"};
  ASSERT_EQ(r.props, want);
  for (size_t i = 0; i < 4; ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(r.col[size_t(k)][i], c.xyz[3 * i + size_t(k)]);
      EXPECT_EQ(r.col[3 + size_t(k)][i], c.arrays[0].f32[3 * i + size_t(k)]);
      EXPECT_EQ(r.col[6 + size_t(k)][i], c.arrays[1].f32[3 * i + size_t(k)]);
    }
    EXPECT_EQ(r.col[9][i], c.arrays[2].f32[i]);
  }
  ASSERT_EQ(r.faces.size(), 4u);
  for (size_t t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r.faces[t][size_t(k)], c.triangles[3 * t + size_t(k)]);
  EXPECT_FALSE(fs::exists(f.string() + ".tmp"));
}

TEST(MeshWriter, ObjHasOneBasedFacesWithNormalsAndBadMeshesThrow) {
  const fs::path f = test_dir() / "t.obj";
  write_obj(f.string(), tetra());
  std::ifstream in(f);
  std::string line;
  int v = 0, vn = 0, faces = 0;
  std::string first_face;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) ++v;
    if (line.rfind("vn ", 0) == 0) ++vn;
    if (line.rfind("f ", 0) == 0 && faces++ == 0) first_face = line;
  }
  EXPECT_EQ(v, 4);
  EXPECT_EQ(vn, 4);
  EXPECT_EQ(faces, 4);
  EXPECT_EQ(first_face, "f 1//1 3//3 2//2");
  PointCloud bad = tetra();
  bad.triangles[4] = 4;  // no vertex 4
  EXPECT_THROW(write_ply((test_dir() / "bad.ply").string(), bad), std::runtime_error);
  bad = tetra();
  bad.arrays[2].f32.pop_back();
  EXPECT_THROW(write_obj((test_dir() / "bad.obj").string(), bad), std::runtime_error);
}

// The series: one file a frame and an index of times; a resumed run cuts it back.
TEST(MeshWriter, SeriesIndexesFramesAndTruncates) {
  const fs::path d = test_dir();
  {
    MeshSeries s(d.string(), "ply");
    for (int k = 0; k < 3; ++k) s.add(0.1 * k, tetra());
  }
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(fs::exists(d / "mesh" / ("surface_00000" + std::to_string(k) + ".ply")));
  MeshSeries again(d.string(), "ply");
  again.truncate(2);
  EXPECT_EQ(again.frames(), 2);
  EXPECT_FALSE(fs::exists(d / "mesh" / "surface_000002.ply"));
  again.add(0.15, tetra());
  const std::string idx = slurp(d / "mesh" / "frames.txt");
  EXPECT_NE(idx.find("2 0.14999999999999999 surface_000002.ply"), std::string::npos) << idx;
  EXPECT_NE(idx.find("1 0.10000000000000001 surface_000001.ply"), std::string::npos) << idx;
}
