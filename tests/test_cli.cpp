// The ferro command line as a user meets it: exit codes, file:line:col messages, and that bad
// input writes nothing and an earlier run is never overwritten without --overwrite.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/shell_helpers.h"

namespace fs = std::filesystem;

namespace {
using ferro_test::Result;

Result ferro(const std::string& args) {
  return ferro_test::sh(std::string(FERRO_BINARY) + " " + args);
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ferro_cli_" + std::to_string(getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

const std::string kSrc = FERRO_SOURCE_DIR;
const std::string kDam = kSrc + "/cases/dam_break.toml";
}  // namespace

// Every file of the bad-input corpus: exit 2, a `file:line:col: key: message` first line,
// and no output directory, for both `check` and `run`.
TEST(Cli, BadCasesExit2WithPositionAndWriteNothing) {
  int files = 0;
  for (const auto& e : fs::directory_iterator(kSrc + "/tests/bad_cases")) {
    if (e.path().extension() != ".toml") continue;
    ++files;
    const std::string f = e.path().string();
    const fs::path out = scratch("bad_" + e.path().stem().string());
    const Result r = ferro("run " + f + " --quiet --out " + out.string());
    EXPECT_EQ(r.code, 2) << f << "\n" << r.out;
    const std::regex pos("^" +
                         std::regex_replace(f, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                         R"(:\d+:\d+: [^:]+: .+)");
    EXPECT_TRUE(std::regex_search(r.out, pos)) << f << "\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << f;
    EXPECT_EQ(ferro("check " + f).code, 2) << f;
  }
  EXPECT_GE(files, 20);
}

TEST(Cli, UnreadableFileAndBadOverride) {
  const fs::path out = scratch("unreadable");
  Result r = ferro("run /nonexistent/case.toml --quiet --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("/nonexistent/case.toml:"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = ferro("run " + kDam + " --quiet --out " + out.string() + " --set fluid.spacing=-1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--set:1:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fluid.spacing"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = ferro("run " + kDam + " --quiet --out " + out.string() + " --set no.such.key=1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

// Memory the machine cannot give is a resource failure, exit 4 with its own message, not "bad
// input" (issue 16): a dam break of ~4 million particles under a 250 MB address-space limit.
TEST(Cli, OutOfMemoryIsAResourceFailureNotBadInput) {
  const fs::path out = scratch("oom");
  const Result r = ferro_test::sh("ulimit -v 250000; " + std::string(FERRO_BINARY) + " run " +
                                  kDam + " --quiet --out " + out.string() +
                                  " --set fluid.spacing=0.0008 --set time.end=0.0001");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("out of host memory"), std::string::npos) << r.out;
}

// The backend's memory guard (engine/cli/run.cpp): a case the loader's coarse host check lets
// through (400 B a particle) but whose buffers cannot fit the backend's available memory (here a
// 144k-particle magnet layer with the tree, ~1.3 kB a fluid particle, under a 200 MB cap) stops
// before allocating anything: exit 4, the need and what is available, no output folder.
TEST(Cli, BackendMemoryGuardStopsBeforeAllocating) {
  const fs::path out = scratch("memguard");
  const Result r = ferro_test::sh(
      "FERRO_MEMORY_LIMIT=200000000 " + std::string(FERRO_BINARY) + " run " +
      std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml --quiet --out " + out.string() +
      " --set fluid.spacing=0.0005 --set 'magnetics.field_method=\"tree\"' --set time.end=0.0001");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("not enough memory on cpu"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1300 B per fluid particle"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out)) << "nothing may be written";
}

// Files that are not case files, output paths that cannot be used, and --resume on what is not
// a resumable run (issue 16): exit 2, a message that names the file, nothing written.
TEST(Cli, BadFilesOutputPathsAndResumeTargets) {
  const fs::path d = scratch("badfiles");
  fs::create_directories(d);
  const auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(d / name, std::ios::binary) << bytes;
    return (d / name).string();
  };
  const std::vector<std::pair<std::string, std::string>> files = {
      {write("empty.toml", ""), "missing required key"},
      {write("garbage.toml", std::string("\x7f\x45\x4c\x46\x02\x01\x00\x00\xcf\xfd\x11", 11)),
       "<syntax>"},
      {write("bad_utf8.toml", "name = \"\xff\xfe\"\n"), "<syntax>"},
      {(d / "a_directory.toml").string(), "cannot read"}};
  fs::create_directories(d / "a_directory.toml");
  for (const auto& [f, what] : files) {
    const fs::path out = d / ("out_" + fs::path(f).filename().string());
    const Result r = ferro("run " + f + " --quiet --out " + out.string());
    EXPECT_EQ(r.code, 2) << f << "\n" << r.out;
    EXPECT_NE(r.out.find(f + ":"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << f;
  }
  // --out naming a file: refused, the file untouched.
  const std::string file_out = write("a_file", "keep me");
  Result r = ferro("run " + kDam + " --quiet --out " + file_out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("not a directory"), std::string::npos) << r.out;
  std::ifstream kept(file_out);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(kept)), std::istreambuf_iterator<char>()),
            "keep me");
  // --out under a directory nobody may write (meaningless as root, who may).
  if (geteuid() != 0) {
    fs::create_directories(d / "read_only");
    fs::permissions(d / "read_only", fs::perms::owner_read | fs::perms::owner_exec);
    r = ferro("run " + kDam + " --quiet --out " + (d / "read_only" / "run").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_FALSE(fs::exists(d / "read_only" / "run"));
    fs::permissions(d / "read_only", fs::perms::owner_all);
  }
  // --resume on a directory that is not a run.
  fs::create_directories(d / "not_a_run");
  r = ferro("run --resume " + (d / "not_a_run").string() + " --quiet");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no checkpoints"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(d / "not_a_run"));
  // --resume on a run whose every checkpoint is corrupt: each skipped by name, then refused.
  {  // (a build without HDF5 writes no checkpoints: nothing to corrupt)
    const fs::path run = d / "corrupt_run";
    r = ferro("run " + kDam + " --quiet --backend cpu --out " + run.string() +
              " --set time.end=0.02 --set output.checkpoint_every=0.005 --stop-after-steps 60");
    int corrupted = 0;
    if (fs::exists(run / "checkpoints"))
      for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
        std::ofstream(e.path(), std::ios::binary | std::ios::trunc) << std::string(500, '\0');
        ++corrupted;
      }
    if (corrupted == 0) GTEST_SKIP() << "no checkpoints written (built without HDF5?)\n" << r.out;
    r = ferro("run --resume " + run.string() + " --quiet");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("skipping checkpoint"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("no readable checkpoint"), std::string::npos) << r.out;
  }
}

TEST(Cli, CudaWithoutDeviceIsAnErrorNotAFallback) {
  const fs::path out = scratch("cuda");
  const Result probe =
      ferro("run " + kDam + " --quiet --backend cuda --set time.end=0 --out " + out.string());
  if (probe.code == 0) GTEST_SKIP() << "a CUDA device is present";
  EXPECT_EQ(probe.code, 2) << probe.out;
  EXPECT_NE(probe.out.find("cuda"), std::string::npos) << probe.out;
  EXPECT_FALSE(fs::exists(out));
}

// time.end = 0 writes the initial frame and stops; a second run into the same directory is
// refused without --overwrite and leaves the first untouched; --overwrite replaces it.
TEST(Cli, EndZeroWritesInitialFrameAndNoSilentOverwrite) {
  const fs::path out = scratch("end0");
  Result r = ferro("run " + kDam + " --quiet --backend cpu --set time.end=0 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(fs::exists(out / "particles.pvd"));
  ASSERT_TRUE(fs::exists(out / "boundary.vtu"));
  ASSERT_TRUE(fs::exists(out / "run.json"));
  std::ifstream pvd(out / "particles.pvd");
  const std::string text((std::istreambuf_iterator<char>(pvd)), std::istreambuf_iterator<char>());
  size_t datasets = 0;
  for (size_t p = text.find("<DataSet"); p != std::string::npos; p = text.find("<DataSet", p + 1))
    ++datasets;
  EXPECT_EQ(datasets, 1u);
  std::ifstream js(out / "run.json");
  const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"steps\": 0"), std::string::npos) << json;
  EXPECT_NE(json.find("\"backend\": \"cpu\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"status\": \"completed\""), std::string::npos) << json;

  const auto before = fs::last_write_time(out / "run.json");
  r = ferro("run " + kDam + " --quiet --set time.end=0 --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--overwrite"), std::string::npos) << r.out;
  EXPECT_EQ(fs::last_write_time(out / "run.json"), before);

  r = ferro("run " + kDam + " --quiet --overwrite --set time.end=0.01 --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(fs::last_write_time(out / "run.json"), before);

  // --overwrite never deletes a directory that is not a ferro output.
  const fs::path foreign = scratch("foreign");
  fs::create_directories(foreign);
  std::ofstream(foreign / "precious.txt") << "keep";
  r = ferro("run " + kDam + " --quiet --overwrite --set time.end=0 --out " + foreign.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(fs::exists(foreign / "precious.txt"));
}

// A short run: run.json names every stage that ran, with seconds, and the particle counts.
TEST(Cli, RunJsonListsStagesAndCounts) {
  const fs::path out = scratch("short");
  const Result r =
      ferro("run " + kDam + " --quiet --backend cpu --set time.end=0.02 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream js(out / "run.json");
  const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  for (const char* k : {"\"Density_Summation_Tait\"", "\"Forces_WCSPH_Becker2007\"",
                        "\"NeighborSearch_UniformGrid\"", "\"git_revision\"", "\"fluid\"",
                        "\"boundary\"", "\"wall_s\"", "\"simulated_time_s\": 0.02"})
    EXPECT_NE(json.find(k), std::string::npos) << k << "\n" << json;
  // dam_break.toml has no surface tension: no surface-tension stage was built.
  EXPECT_EQ(json.find("SurfaceTension"), std::string::npos);
  // What set the time step: every step is counted once, under one bound; the WCSPH dam break
  // runs at the acoustic CFL bound (c = 10 sqrt(2 g h) ~ 30 m/s: h / c ~ 1e-4 s, far under
  // dt_max 1 ms and the viscous bound), and it has no capillary bound.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"steps\": ([0-9]+)")));
  const long long steps = std::stoll(m[1]);
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"steps_bound_by\": \\{([^}]*)\\}")));
  const std::string by = m[1];
  long long sum = 0, velocity = -1;
  const std::regex entry("\"([a-z_]+)\": ([0-9]+)");
  for (std::sregex_iterator it(by.begin(), by.end(), entry), e; it != e; ++it) {
    sum += std::stoll((*it)[2]);
    if ((*it)[1] == "velocity") velocity = std::stoll((*it)[2]);
  }
  EXPECT_GT(steps, 0);
  EXPECT_EQ(sum, steps) << by;
  EXPECT_EQ(velocity, steps) << by;
  EXPECT_NE(json.find("\"capillary_s\": null"), std::string::npos) << json;
}

// [output] mesh = "ply": the surface of every frame also as DIR/mesh/surface_NNNNNN.ply, the same
// vertices as that frame's surface.vtp (with its spikes), indexed by time in frames.txt; and a
// [view] recorded in run.json.
TEST(Cli, MeshExportWritesOnePlyPerSurfaceFrame) {
  const fs::path out = scratch("mesh");
  const Result r = ferro("run " + kSrc +
                         "/cases/magnet_below.toml --quiet --backend cpu --set fluid.spacing=0.003 "
                         "--set time.end=0.05 --set output.mesh=ply --set "
                         "'view.position=[-0.05,-0.1,0.08]' --set 'view.focal_point=[0.03,0.03,0]' "
                         "--out " +
                         out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto read = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  int frames = 0;
  for (; fs::exists(out / "surface" / ("surface_00000" + std::to_string(frames) + ".vtp"));
       ++frames) {
    const std::string k = "00000" + std::to_string(frames);
    const std::string vtp = read(out / "surface" / ("surface_" + k + ".vtp"));
    const std::string ply = read(out / "mesh" / ("surface_" + k + ".ply"));
    std::smatch a, b;
    ASSERT_TRUE(std::regex_search(vtp, a, std::regex("NumberOfPoints=\"([0-9]+)\"")));
    ASSERT_TRUE(std::regex_search(ply, b, std::regex("element vertex ([0-9]+)\n"))) << k;
    EXPECT_EQ(a[1], b[1]) << "frame " << k;
    EXPECT_GT(std::stoll(a[1]), 100);
    for (const char* p : {"property float nx\n", "property float velocity_z\n",
                          "property float H\n", "property float displacement\n"})
      EXPECT_NE(ply.find(p), std::string::npos) << p;
  }
  EXPECT_EQ(frames, 3);  // t = 0, 1/30 and the end, 0.05 s
  // [view] (here from --set) goes to run.json for scripts/render.py, up and angle defaulted.
  const std::string js = read(out / "run.json");
  EXPECT_NE(js.find("\"view\""), std::string::npos) << js;
  EXPECT_NE(js.find("\"view_angle_deg\": 30"), std::string::npos) << js;
  const std::string idx = read(out / "mesh" / "frames.txt");
  EXPECT_NE(idx.find("2 0.050000000000000003 surface_000002.ply"), std::string::npos) << idx;
}

// A magnet case end to end: field lines and the sampled field next to the particles, and
// every magnetization solve recorded in run.json.
TEST(Cli, MagnetCaseWritesFieldLinesFieldGridAndSolves) {
  const fs::path out = scratch("magnet");
  const Result r = ferro("run " + kSrc +
                         "/cases/magnet_below.toml --quiet --backend cpu --set fluid.spacing=0.004 "
                         "--set time.end=0.004 --set output.fps=500 --set fieldlines.count=4 "
                         "--set 'fieldlines.grid=[4,3,2]' --out " +
                         out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"particles.pvd", "fieldlines.pvd", "field.pvd", "run.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  int vtp = 0, vti = 0;
  for (const auto& e : fs::directory_iterator(out / "fieldlines"))
    vtp += e.path().extension() == ".vtp";
  for (const auto& e : fs::directory_iterator(out / "field")) vti += e.path().extension() == ".vti";
  EXPECT_EQ(vtp, 3);  // t = 0, 0.002, 0.004
  EXPECT_EQ(vti, 3);
  std::ifstream js(out / "run.json");
  const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  for (const char* k : {"\"magnetics\"", "\"solve_iterations\"", "\"solve_residual\"",
                        "\"Magnetization_ConjugateGradient\"", "\"MagneticForce_Kelvin\"",
                        "\"DipoleField_AllPairs\"", "\"unconverged_solves\": 0"})
    EXPECT_NE(json.find(k), std::string::npos) << k << "\n" << json;
}
