// Nothing lost: checkpoints, --resume (bit-identical on the CPU), a corrupt checkpoint skipped,
// SIGINT and SIGTERM (checkpoint, exit 130, resumable), and a blow-up (exit 3, outputs and
// checkpoints kept), all through the ferro CLI as a user meets it.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/checkpoint.h"
#include "tests/shell_helpers.h"

namespace fs = std::filesystem;

namespace {
using ferro_test::Result;
using ferro_test::sh;
const std::string kFerro = FERRO_BINARY;
const std::string kCase = std::string(FERRO_SOURCE_DIR) + "/cases/dam_break.toml";
const std::string kSets =
    " --quiet --backend cpu --set time.end=0.2 --set output.checkpoint_every=0.05 "
    "--set output.fps=20";
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ferro_ckpt_" + std::to_string(getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}
std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
// The uninterrupted reference run, made once.
const fs::path& reference() {
  static const fs::path ref = [] {
    const fs::path d = scratch("reference");
    const Result r = sh(kFerro + " run " + kCase + kSets + " --out " + d.string());
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return ref;
}
// Every frame of `run` is byte-identical to the reference's.
void expect_same_frames(const fs::path& run) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(reference() / "particles")) {
    const fs::path other = run / "particles" / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(slurp(e.path()), slurp(other)) << "frame differs: " << other;
    ++n;
  }
  EXPECT_EQ(n, 5);
  EXPECT_EQ(slurp(reference() / "particles.pvd").size(), slurp(run / "particles.pvd").size());
}
}  // namespace

TEST(Checkpoint, KilledRunResumesBitIdentical) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  const fs::path d = scratch("killed");
  // Stop abruptly after 450 steps (t ~ 0.13 s), as a killed process would.
  Result r =
      sh(kFerro + " run " + kCase + kSets + " --out " + d.string() + " --stop-after-steps 450");
  EXPECT_EQ(r.code, 1) << r.out;
  ASSERT_TRUE(fs::exists(d / "checkpoints" / "ckpt_000002.h5")) << r.out;  // t = 0, 0.05, 0.1
  // Resume on another thread count: the CPU result does not depend on it.
  r = sh("OMP_NUM_THREADS=1 " + kFerro + " run --resume " + d.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("ckpt_000002.h5"), std::string::npos) << r.out;
  expect_same_frames(d);
}

TEST(Checkpoint, CorruptNewestIsSkipped) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  const fs::path d = scratch("corrupt");
  Result r =
      sh(kFerro + " run " + kCase + kSets + " --out " + d.string() + " --stop-after-steps 450");
  ASSERT_TRUE(fs::exists(d / "checkpoints" / "ckpt_000002.h5")) << r.out;
  // Truncate the newest checkpoint to half; flip a bit in the middle of the one before: the
  // resume skips both and starts from the oldest.
  const fs::path newest = d / "checkpoints" / "ckpt_000002.h5";
  fs::resize_file(newest, fs::file_size(newest) / 2);
  // The middle of the file lies in the particle arrays, which the checksum covers.
  const fs::path older = d / "checkpoints" / "ckpt_000001.h5";
  std::string bytes = slurp(older);
  bytes[bytes.size() / 2] = char(bytes[bytes.size() / 2] ^ 0x10);
  std::ofstream(older, std::ios::binary | std::ios::trunc) << bytes;
  r = sh(kFerro + " run --resume " + d.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  const size_t first = r.out.find("skipping checkpoint");
  ASSERT_NE(first, std::string::npos) << r.out;
  EXPECT_NE(r.out.find("skipping checkpoint", first + 1), std::string::npos)
      << "both damaged checkpoints must be skipped\n"
      << r.out;
  EXPECT_NE(r.out.find("resuming from " + (d / "checkpoints" / "ckpt_000000.h5").string()),
            std::string::npos)
      << r.out;
  expect_same_frames(d);
}

TEST(Checkpoint, ChecksumCatchesAFlippedByte) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  const fs::path d = scratch("flip");
  fs::create_directories(d);
  ferro::CheckpointData data;
  data.f32["x"] = std::vector<float>(1000, 1.5f);
  data.scalars["t"] = 0.25;
  const std::string path = (d / "c.h5").string();
  ferro::write_checkpoint(path, data);
  EXPECT_EQ(ferro::read_checkpoint(path).f32.at("x").size(), 1000u);
  // Find the float data (1.5f = 0x3fc00000) and change one value.
  std::string bytes = slurp(path);
  const std::string pattern("\x00\x00\xc0\x3f\x00\x00\xc0\x3f", 8);
  const size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 2] = '\x41';
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_THROW(ferro::read_checkpoint(path), ferro::CheckpointError);
}

// Start the run, wait (at most 60 s) for its second frame, send `sig`; the run must not have
// finished (its remaining 0.15 s take seconds, the poll 20 ms).
static void expect_signal_checkpoints_and_exits130(const char* sig) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  const fs::path d = scratch(std::string("signal_") + sig);
  const std::string frame1 = (d / "particles/particles_000001.vtu").string();
  const std::string cmd = "(" + kFerro + " run " + kCase + kSets + " --out " + d.string() +
                          " & pid=$!; i=0; while [ ! -f " + frame1 +
                          " ] && [ $i -lt 3000 ]; do sleep 0.02; i=$((i+1)); done; "
                          "[ -f " +
                          frame1 + " ] || echo no-frame; kill -" + sig +
                          " $pid; wait $pid; echo rc=$?)";
  Result r = sh(cmd);
  ASSERT_EQ(r.out.find("no-frame"), std::string::npos) << "no second frame in 60 s\n" << r.out;
  ASSERT_EQ(r.out.find("rc=0"), std::string::npos) << "the run finished before the signal";
  EXPECT_NE(r.out.find("rc=130"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::string("SIG") + sig), std::string::npos) << r.out;
  EXPECT_NE(slurp(d / "run.json").find("\"status\": \"interrupted\""), std::string::npos);
  r = sh(kFerro + " run --resume " + d.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  expect_same_frames(d);  // the interrupt's checkpoint is mid-frame: still bit-identical
}

TEST(Checkpoint, SigintWritesACheckpointAndExits130) {
  expect_signal_checkpoints_and_exits130("INT");
}
TEST(Checkpoint, SigtermWritesACheckpointAndExits130) {
  expect_signal_checkpoints_and_exits130("TERM");
}

// The CPU backend gives the same bits for any thread count (README), so a run killed on one
// thread count resumes on another bit-identical to the reference (one thread, as ctest runs
// it): 2 -> 1 and 1 -> 2. The killed run stops after 400 of its ~700 steps, past two
// checkpoints (every 0.05 s).
TEST(Checkpoint, ResumeOnAnotherThreadCountIsBitIdentical) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  for (const auto& [first, second] : {std::pair{"2", "1"}, std::pair{"1", "2"}}) {
    const fs::path d = scratch(std::string("threads_") + first + "_" + second);
    Result r = sh(std::string("OMP_NUM_THREADS=") + first + " " + kFerro + " run " + kCase + kSets +
                  " --out " + d.string() + " --stop-after-steps 400");
    ASSERT_NE(r.code, 0) << "the run was not stopped\n" << r.out;
    r = sh(std::string("OMP_NUM_THREADS=") + second + " " + kFerro + " run --resume " + d.string() +
           " --quiet");
    ASSERT_EQ(r.code, 0) << r.out;
    SCOPED_TRACE(std::string(first) + " -> " + second + " threads");
    expect_same_frames(d);
  }
}

// Determinism across thread counts beyond WCSPH: DFSPH (its iterative solves reduce over
// particles), and a magnet case with the mutual solve and seeds (cases/magnet_below.toml,
// coarse and short): 1 and 2 threads write the same bytes.
TEST(Checkpoint, DfsphAndSeedsAreTheSameOnOneAndTwoThreads) {
  const std::string below = std::string(FERRO_SOURCE_DIR) + "/cases/magnet_below.toml";
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"dfsph", kCase + " --quiet --backend cpu --set time.end=0.1 --set output.fps=20 "
                        "--set output.checkpoint_every=0 --set sph.solver=dfsph"},
      {"seeds", below + " --quiet --backend cpu --set time.end=0.02 --set output.fps=100 "
                        "--set output.checkpoint_every=0 --set fluid.spacing=0.003"}};
  for (const auto& [name, args] : runs) {
    const fs::path a = scratch(name + "_1"), b = scratch(name + "_2");
    Result r = sh("OMP_NUM_THREADS=1 " + kFerro + " run " + args + " --out " + a.string());
    ASSERT_EQ(r.code, 0) << r.out;
    r = sh("OMP_NUM_THREADS=2 " + kFerro + " run " + args + " --out " + b.string());
    ASSERT_EQ(r.code, 0) << r.out;
    int frames = 0;
    for (const char* series : {"particles", "seeds"}) {
      if (!fs::exists(a / series)) continue;
      for (const auto& e : fs::directory_iterator(a / series)) {
        EXPECT_EQ(slurp(e.path()), slurp(b / series / e.path().filename()))
            << name << ": " << e.path().filename() << " differs between 1 and 2 threads";
        ++frames;
      }
    }
    EXPECT_GE(frames, name == "seeds" ? 6 : 3) << name;
  }
}

// A full disk mid-run (issue 16), as a file-size limit of 110 kB with SIGXFSZ ignored, so a
// write fails with EFBIG: the t = 0 checkpoint (97 kB) and frame 0 (25 kB) fit, frame 1
// (123 kB) does not. The run stops with the resource code 4 and says "disk full"; what was
// written stays valid: frame 0 is the reference's, and once there is room again --resume
// finishes bit-identical to the reference.
TEST(Checkpoint, FullDiskMidRunExits4AndKeepsTheLastCheckpoint) {
  if (!ferro::checkpoints_available()) GTEST_SKIP() << "built without HDF5";
  const fs::path d = scratch("disk_full");
  // bash: its ulimit -f counts kB (dash's, /bin/sh here, counts 512-byte blocks).
  Result r = sh("bash -c \"ulimit -f 110; trap '' XFSZ; " + kFerro + " run " + kCase + kSets +
                " --out " + d.string() + "\"");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("disk full"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(d / "checkpoints" / "ckpt_000000.h5")) << r.out;
  EXPECT_EQ(slurp(d / "particles" / "particles_000000.vtu"),
            slurp(reference() / "particles" / "particles_000000.vtu"));
  EXPECT_NE(slurp(d / "run.json").find("\"status\": \"failed: disk full"), std::string::npos);
  r = sh(kFerro + " run --resume " + d.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  expect_same_frames(d);
}

TEST(Checkpoint, BlowUpExits3AndKeepsOutputs) {
  // A far too small speed of sound compresses the column past solver.max_compression: the
  // guard names the step, time, particle and quantity; retries halve dt from the last
  // checkpoint and give up after max_retries; frames and checkpoints stay.
  const fs::path d = scratch("blowup");
  const Result r = sh(kFerro + " run " + kCase + kSets + " --out " + d.string() +
                      " --set sph.speed_of_sound=0.5 --set solver.on_instability=retry "
                      "--set solver.max_retries=2");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("numerical blow-up: step"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("density"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("retry 2 of 2"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "particles.pvd"));
  const std::string js = slurp(d / "run.json");
  EXPECT_NE(js.find("\"status\": \"failed: step"), std::string::npos) << js;
  EXPECT_NE(js.find("\"retries\": "), std::string::npos) << js;
  if (ferro::checkpoints_available()) {
    EXPECT_FALSE(fs::is_empty(d / "checkpoints"));
  }
}

// The same through the API with magnets (magnetization warm start, solve counters, update
// cadence) and an HDF5 round trip: bit-identical on the CPU.
#include "tests/sim_helpers.h"

// force "traction" too: its held part (the fluid's own field between solves) is checkpointed.
void magnet_run_restores_bit_identical(const std::string& force) {
  using namespace ferro;
  Case c = water_case({0, 0, 0}, {0.04, 0.02, 0.02}, 0.002);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.04, 0.02, 0.006}));
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Dipole;
  m.position = {0.03, 0.01, -0.01};
  m.moment = {0, 0, 0.3};
  m.keys.push_back(MagnetKey{0.02, Vec3d{0.02, 0.01, -0.008}, {}, {}, {}});
  c.magnets.push_back(m);
  c.magnetics.law = "langevin";
  c.magnetics.saturation = 3e4;
  c.magnetics.update_every = 3;
  c.magnetics.force = force;
  Simulation a(c, Backend::Cpu), part(c, Backend::Cpu);
  for (int i = 0; i < 60; ++i) a.step(1.0);
  for (int i = 0; i < 25; ++i) part.step(1.0);
  CheckpointData d = part.checkpoint();
  if (checkpoints_available()) {
    const fs::path dir = scratch("api");
    fs::create_directories(dir);
    write_checkpoint((dir / "c.h5").string(), d);
    d = read_checkpoint((dir / "c.h5").string());
  }
  Simulation resumed(c, Backend::Cpu);
  resumed.restore(d);
  for (int i = 0; i < 35; ++i) resumed.step(1.0);
  const auto xa = a.positions(), xr = resumed.positions();
  ASSERT_EQ(xa.size(), xr.size());
  for (size_t i = 0; i < xa.size(); ++i) {
    ASSERT_EQ(xa[i].x, xr[i].x) << i;
    ASSERT_EQ(xa[i].y, xr[i].y) << i;
    ASSERT_EQ(xa[i].z, xr[i].z) << i;
  }
  EXPECT_EQ(a.magnetics()->solves, resumed.magnetics()->solves);
  EXPECT_EQ(a.magnetics()->total_iterations, resumed.magnetics()->total_iterations);
}

TEST(Checkpoint, MagnetRunRestoresBitIdentical) { magnet_run_restores_bit_identical("kelvin"); }
TEST(Checkpoint, TractionRunRestoresBitIdentical) { magnet_run_restores_bit_identical("traction"); }

// [spikes] method = "physical": the spike frames recorded before the checkpoint come back with
// it (run.json lists every frame from t = 0 after a resume), and the run goes on bit for bit.
TEST(Checkpoint, PhysicalSpikeFramesSurviveARestore) {
  using namespace ferro;
  const Case c =
      load_case(std::string(FERRO_SOURCE_DIR) + "/cases/rosensweig_apg512a.toml",
                {"fluid.spacing=0.0024", "domain.max=[0.04,0.04,0.02]",
                 "fluid.block[0].max=[0.04,0.04,0.0072]", "magnet[0].key[0].field=[0,0,25000]",
                 "magnet[0].field=[0,0,25000]", "magnet[0].key[1].field=[0,0,25000]"});
  Simulation a(c, Backend::Cpu), part(c, Backend::Cpu);
  for (Simulation* s : {&a, &part}) s->record_spike_pattern();
  for (int i = 0; i < 40; ++i) a.step(1.0);
  for (int i = 0; i < 20; ++i) part.step(1.0);
  a.record_spike_pattern();  // a: frames at 0 and at step 40
  part.record_spike_pattern();
  CheckpointData d = part.checkpoint();
  if (checkpoints_available()) {
    const fs::path dir = scratch("physical");
    fs::create_directories(dir);
    write_checkpoint((dir / "c.h5").string(), d);
    d = read_checkpoint((dir / "c.h5").string());
  }
  Simulation resumed(c, Backend::Cpu);
  resumed.restore(d);
  ASSERT_EQ(resumed.pattern_frames().size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const auto &p = part.pattern_frames()[k], &r = resumed.pattern_frames()[k];
    EXPECT_EQ(p.t, r.t);
    EXPECT_EQ(p.relief, r.relief);
    ASSERT_EQ(p.tips.size(), r.tips.size());
    for (size_t q = 0; q < p.tips.size(); ++q) {
      EXPECT_EQ(p.tips[q].x, r.tips[q].x);
      EXPECT_EQ(p.tips[q].height, r.tips[q].height);
    }
    EXPECT_EQ(p.stats.interior, r.stats.interior);
  }
  for (int i = 0; i < 20; ++i) resumed.step(1.0);
  resumed.record_spike_pattern();
  const auto xa = a.positions(), xr = resumed.positions();
  ASSERT_EQ(xa.size(), xr.size());
  for (size_t i = 0; i < xa.size(); ++i) ASSERT_EQ(xa[i].z, xr[i].z) << i;
  EXPECT_EQ(a.pattern_frames().back().tips.size(), resumed.pattern_frames().back().tips.size());
  EXPECT_EQ(a.pattern_frames().back().relief, resumed.pattern_frames().back().relief);
}
