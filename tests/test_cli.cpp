// The ferro command line as a user meets it: exit codes, file:line:col messages, and that bad
// input writes nothing and an earlier run is never overwritten without --overwrite.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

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
