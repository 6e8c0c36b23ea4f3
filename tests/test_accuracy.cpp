// `ferro bench accuracy`: its metrics against analytic answers, the report on a tiny magnet
// case (one CSV row per applicable setting, finite errors and times), and [quality] presets.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "engine/accuracy_metrics.h"
#include "engine/surface.h"
#include "io/case.h"
#include "tests/shell_helpers.h"

namespace fs = std::filesystem;
using namespace ferro;

namespace {

// A closed sphere of radius R around c: the iso-surface of R - |x - c| on a grid of cube h.
SurfaceMesh sphere_mesh(Vec3 c, float R, float h) {
  const int n = int(std::ceil(2 * (R + 2 * h) / h)) + 1;
  const int dims[3] = {n, n, n};
  const Vec3 lo{c.x - R - 2 * h, c.y - R - 2 * h, c.z - R - 2 * h};
  std::vector<float> f(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 x{lo.x + i * h, lo.y + j * h, lo.z + k * h};
        f[(size_t(k) * n + j) * n + i] = R - norm(x - c);
      }
  return extract_isosurface(f, lo, h, dims, 0.0f);
}

// The unit cube [0,1]^3 shifted by d, 12 outward triangles.
SurfaceMesh cube_mesh(Vec3 d) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertex.push_back({float(i & 1) + d.x, float((i >> 1) & 1) + d.y, float((i >> 2) & 1) + d.z});
  m.normal.assign(8, Vec3{0, 0, 1});
  m.tri = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
           2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return m;
}

std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::string cur;
    bool q = false;
    for (size_t i = 0; i < line.size(); ++i) {
      const char ch = line[i];
      if (q && ch == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cur += '"', ++i;
      else if (ch == '"')
        q = !q;
      else if (ch == ',' && !q)
        out.push_back(cur), cur.clear();
      else
        cur += ch;
    }
    out.push_back(cur);
    return out;
  };
  std::string line;
  if (!std::getline(f, line)) return rows;
  const std::vector<std::string> head = split(line);
  while (std::getline(f, line)) {
    const std::vector<std::string> v = split(line);
    EXPECT_EQ(v.size(), head.size()) << line;
    std::map<std::string, std::string> r;
    for (size_t i = 0; i < head.size() && i < v.size(); ++i) r[head[i]] = v[i];
    rows.push_back(r);
  }
  return rows;
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ferro_acc_" + std::to_string(getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

const std::string kSrc = FERRO_SOURCE_DIR;
const std::string kTiny = kSrc + "/tests/data/accuracy_tiny.toml";
}  // namespace

TEST(AccuracyMetrics, ClosestPointOnTriangleRegions) {
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  auto near = [](Vec3 p, Vec3 q) { return norm(p - q) < 1e-6f; };
  EXPECT_TRUE(near(closest_point_on_triangle({0.2f, 0.2f, 3}, a, b, c), {0.2f, 0.2f, 0}));  // face
  EXPECT_TRUE(near(closest_point_on_triangle({-1, -1, 0}, a, b, c), a));               // vertex
  EXPECT_TRUE(near(closest_point_on_triangle({0.5f, -2, 1}, a, b, c), {0.5f, 0, 0}));  // edge
  EXPECT_TRUE(near(closest_point_on_triangle({1, 1, 0}, a, b, c), {0.5f, 0.5f, 0}));   // hypotenuse
}

TEST(AccuracyMetrics, UnitCubeVolumeAndShiftedCubeDistance) {
  const SurfaceMesh a = cube_mesh({0, 0, 0});
  EXPECT_NEAR(a.volume(), 1.0, 1e-6);
  const MeshDistance self = mesh_distance(a, a);
  EXPECT_NEAR(self.hausdorff, 0, 1e-7);
  // Shifted by 0.1 m along x: the corners of each x face that the other cube does not contain
  // are 0.1 m from it, the others lie on it.
  const MeshDistance d = mesh_distance(a, cube_mesh({0.1f, 0, 0}));
  EXPECT_NEAR(d.hausdorff, 0.1, 1e-6);
  EXPECT_GT(d.mean, 0.0);
  EXPECT_LT(d.mean, 0.1);
}

TEST(AccuracyMetrics, ConcentricSpheresDistanceIsTheRadiusDifference) {
  const float h = 0.02f;
  const SurfaceMesh in = sphere_mesh({0.1f, 0.2f, 0.3f}, 0.5f, h);
  const SurfaceMesh out = sphere_mesh({0.1f, 0.2f, 0.3f}, 0.6f, h);
  ASSERT_GT(in.triangles(), 1000u);
  // Chords of a grid-cube-sized triangle sit within h^2 / (8 R) of the sphere.
  const MeshDistance d = mesh_distance(in, out);
  EXPECT_NEAR(d.hausdorff, 0.1, 2e-3);
  EXPECT_NEAR(d.mean, 0.1, 1e-3);
  EXPECT_NEAR(in.volume(), 4.0 / 3.0 * M_PI * 0.125, 0.01 * 4.0 / 3.0 * M_PI * 0.125);
  EXPECT_TRUE(std::isnan(mesh_distance(in, SurfaceMesh{}).hausdorff));
}

TEST(AccuracyMetrics, FieldDensityHeightAndSeedMetrics) {
  const std::vector<Vec3> Href{{1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  std::vector<Vec3> H;
  for (const Vec3& v : Href) H.push_back(1.1f * v);
  const FieldError e = field_error(H, Href);
  EXPECT_NEAR(e.rel_rms, 0.1, 1e-6);
  EXPECT_NEAR(e.rel_max, 0.3 / std::sqrt(14.0 / 3), 1e-6);  // max |dH| / rms |Href|

  const DensityError d = density_error({1010, 990, 1000, 1030}, 1000);
  EXPECT_NEAR(d.mean, 0.0125, 1e-6);
  EXPECT_NEAR(d.max, 0.03, 1e-6);
  EXPECT_NEAR(d.compression_mean, 0.01, 1e-6);
  EXPECT_NEAR(d.compression_max, 0.03, 1e-6);
  EXPECT_NEAR(density_difference({1010, 990}, {1000, 1000}, 1000), 0.01, 1e-6);

  // Two columns (1 m wide): tops at 2 and 4 m.
  const SurfaceHeights s = surface_heights({{0.1f, 0.1f, 1}, {0.2f, 0.2f, 2}, {1.5f, 0.1f, 4}}, 1);
  EXPECT_NEAR(s.mean, 3, 1e-6);
  EXPECT_NEAR(s.peak, 4, 1e-6);

  EXPECT_NEAR(mean_nearest_distance({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0.5f}, {5, 0, 0}}),
              0.5 * (0.5 + std::sqrt(1.25)), 1e-6);
  EXPECT_TRUE(std::isnan(mean_nearest_distance({}, {{0, 0, 0}})));
}

// The report on the tiny magnet case: one row per applicable setting (a row the parser does
// not accept is skipped with a note), every error and time finite.
TEST(AccuracyReport, TinyMagnetCaseOneFiniteRowPerSetting) {
  const fs::path out = scratch("tiny");
  const fs::path grid = scratch("grid.txt");
  std::ofstream(grid) << "# test grid\n"
                         "reference time.cfl=0.2 magnetics.tolerance=1e-6 surface.cube=0.5\n"
                         "baseline\n"
                         "time time.cfl=0.6\n"
                         "magnetics magnetics.solver=none\n"
                         "magnetics magnetics.tolerance=1e-2\n"
                         "sph sph.no_such_knob=1\n"
                         "surface surface.cube=1\n"
                         "surface surface.mode=anisotropic\n";
  const ferro_test::Result r = ferro_test::sh(std::string(FERRO_BINARY) + " bench accuracy " +
                                              kTiny + " --backend cpu --no-plot --quiet --grid " +
                                              grid.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rows = read_csv(out / "accuracy.csv");
  ASSERT_EQ(rows.size(), 7u);  // the reference + 6 rows (sph.no_such_knob skipped)
  const char* finite[] = {"wall_s_per_sim_s",    "step_s_per_sim_s",    "mean_dt_s",
                          "field_rel_rms",       "field_fixed_rel_rms", "density_vs_ref_rms",
                          "compression_max",     "height_mean_diff_m",  "surface_hausdorff_m",
                          "surface_mean_dist_m", "volume_rel_diff"};
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("status"), "ok") << row.at("knob") << ": " << row.at("reason");
    for (const char* k : finite) {
      const double v = std::strtod(row.at(k).c_str(), nullptr);
      EXPECT_TRUE(std::isfinite(v)) << row.at("knob") << " " << k << " = " << row.at(k);
    }
    EXPECT_GT(std::strtod(row.at("wall_s_per_sim_s").c_str(), nullptr), 0) << row.at("knob");
    EXPECT_GT(std::stoll(row.at("steps")), 0) << row.at("knob");
  }
  EXPECT_EQ(rows[0].at("family"), "reference");
  // Magnetization "none" leaves out the fluid's own field: a large fixed-configuration error.
  for (const auto& row : rows) {
    if (row.at("knob") == "magnetics.solver=none") {
      EXPECT_GT(std::strtod(row.at("field_fixed_rel_rms").c_str(), nullptr), 1e-3);
    }
  }
  std::ifstream md(out / "accuracy.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("sph.no_such_knob=1: skipped"), std::string::npos) << text;
  EXPECT_NE(text.find("commit"), std::string::npos);
  // Written after every row while running; the finished table says nothing of being partial.
  EXPECT_EQ(text.find("partial"), std::string::npos) << text;
}

// --grid spikes (issue 17): the physical mode is the reference, taken whole (it needs the
// traction), and the seed mode the row; both get the spike columns, measured by the physical
// mode's finder, and the hexagonal spacing of the linear theory (APG512a: 2 lambda_c / sqrt3 =
// 11.52 mm, Gollwitzer et al. 2007). A case the physical mode refuses, or one without [spikes],
// exits 2.
TEST(AccuracyReport, SpikesGridPutsThePhysicalAndSeedModesSideBySide) {
  const fs::path out = scratch("spikes");
  const std::string apg = kSrc + "/cases/rosensweig_apg512a.toml";
  const ferro_test::Result r = ferro_test::sh(
      std::string(FERRO_BINARY) + " bench accuracy " + apg +
      " --backend cpu --no-plot --quiet --grid spikes --end 0.02 --set fluid.spacing=0.002 --out " +
      out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rows = read_csv(out / "accuracy.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("overrides"), "spikes.method=physical magnetics.force=traction");
  EXPECT_EQ(rows[1].at("overrides"), "spikes.method=dynamic magnetics.force=kelvin");
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("status"), "ok") << row.at("knob") << ": " << row.at("reason");
    for (const char* k : {"spike_tips", "spike_tips_interior", "eps", "hex_spacing_m"})
      EXPECT_TRUE(std::isfinite(std::strtod(row.at(k).c_str(), nullptr))) << k;
    EXPECT_NEAR(std::strtod(row.at("hex_spacing_m").c_str(), nullptr), 11.52e-3, 0.01e-3);
    // 0.02 s into the 1 s ramp: B is 2% of 18.87 mT, far below the onset (eps ~ -1).
    EXPECT_LT(std::strtod(row.at("eps").c_str(), nullptr), -0.99);
  }
  // The seed mode ran with seeds (the physical mode has none): its seed column is a count.
  EXPECT_TRUE(std::isfinite(std::strtod(rows[1].at("seed_count").c_str(), nullptr)));
  std::ifstream md(out / "accuracy.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Spikes at t = 0.02 s"), std::string::npos) << text;

  // Too coarse for the physical mode (4 spacings per lambda_c at least): exit 2 with the
  // loader's position, and nothing measured.
  const fs::path bad = scratch("spikes_coarse");
  const ferro_test::Result c = ferro_test::sh(
      std::string(FERRO_BINARY) + " bench accuracy " + kSrc +
      "/cases/magnet_below.toml --backend cpu --no-plot --quiet --grid spikes --end 0.01 --set "
      "fluid.spacing=0.003 --out " +
      bad.string());
  EXPECT_EQ(c.code, 2) << c.out;
  EXPECT_NE(c.out.find("fluid.spacing"), std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(bad / "accuracy.csv"));
  const ferro_test::Result n = ferro_test::sh(
      std::string(FERRO_BINARY) + " bench accuracy " + kTiny +
      " --backend cpu --no-plot --quiet --grid spikes --end 0.01 --out " + bad.string());
  EXPECT_EQ(n.code, 2) << n.out;
  EXPECT_NE(n.out.find("no [spikes]"), std::string::npos) << n.out;
}

namespace {
const char* kPresetCase = R"(name = "p"
[quality]
preset = "%s"
[time]
%s
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[fluid]
spacing = 0.01
[surface]
)";
std::string preset_case(const std::string& preset, const std::string& time_keys = "") {
  char buf[1024];
  std::snprintf(buf, sizeof buf, kPresetCase, preset.c_str(), time_keys.c_str());
  return buf;
}
}  // namespace

TEST(AccuracyPreset, PresetSetsDefaultsAndExplicitKeysWin) {
  const Case none = load_case_text(
      "name = \"p\"\n[domain]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n[fluid]\nspacing = 0.01\n",
      "none.toml");
  const Case preview = load_case_text(preset_case("preview"), "p.toml");
  const Case fin = load_case_text(preset_case("final"), "p.toml");
  EXPECT_EQ(preview.quality.preset, "preview");
  EXPECT_EQ(none.quality.preset, "");
  // preview is cheaper than final on every knob it sets.
  EXPECT_GT(preview.time.cfl, fin.time.cfl);
  EXPECT_GT(preview.magnetics.tolerance, fin.magnetics.tolerance);
  EXPECT_GT(preview.surface.cube, fin.surface.cube);
  EXPECT_GT(preview.magnetics.theta, fin.magnetics.theta);
  EXPECT_EQ(preview.magnetics.field_method, "auto");    // the tree where it is the faster
  EXPECT_EQ(none.magnetics.field_method, "all_pairs");  // no preset: the case's default
  // An explicit key in the case, and --set, override the preset.
  EXPECT_DOUBLE_EQ(load_case_text(preset_case("preview", "cfl = 0.3"), "p.toml").time.cfl, 0.3);
  EXPECT_DOUBLE_EQ(load_case_text(preset_case("preview"), "p.toml", {"time.cfl=0.25"}).time.cfl,
                   0.25);
  EXPECT_EQ(load_case_text(preset_case("final"), "p.toml", {"surface.mode=isotropic"}).surface.mode,
            "isotropic");
  // A preset can be chosen by --set too.
  EXPECT_EQ(load_case_text(preset_case("final"), "p.toml", {"quality.preset=preview"}).time.cfl,
            preview.time.cfl);
}

TEST(AccuracyPreset, UnknownPresetIsExit2WithPosition) {
  try {
    load_case_text(preset_case("ultra"), "p.toml");
    FAIL() << "accepted an unknown preset";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line, 3);
    EXPECT_EQ(e.column, 10);
    EXPECT_EQ(e.key, "quality.preset");
  }
  const std::string bad = kSrc + "/tests/bad_cases/quality_unknown_preset.toml";
  const ferro_test::Result r = ferro_test::sh(std::string(FERRO_BINARY) + " check " + bad);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(bad + ":5:10: quality.preset: must be one of"), std::string::npos) << r.out;
}
