// Case-file loader: example cases, the bad-case corpus, --set overrides, particle estimate.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "io/case.h"
#include "io/case_internal.h"

namespace {

using ferro::Case;
using ferro::CaseError;
using ferro::FluidBlock;
using ferro::load_case;
using ferro::load_case_text;

const double kPi = 3.14159265358979323846;
const std::string kSource = FERRO_SOURCE_DIR;
const std::string kBadDir = kSource + "/tests/bad_cases";

// A valid case to build on: 1 m box, one water block.
const std::string kBase = R"(name = "t"
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[fluid]
spacing = 0.1
[[fluid.block]]
min = [0, 0, 0]
max = [0.5, 0.5, 0.5]
[[fluid.block]]
shape = "sphere"
center = [0.7, 0.7, 0.7]
radius = 0.2
)";

// kBase plus a dipole below the tank, a bar above it and a uniform field, each with one key.
const std::string kMagnetBase = kBase + R"(
[[magnet]]
kind = "dipole"
position = [0.5, 0.5, -0.5]
moment = [0, 0, 2]
[[magnet.key]]
t = 1
[[magnet]]
kind = "bar"
position = [0.5, 0.5, 1.5]
size = [0.1, 0.1, 0.2]
magnetization = [0, 0, 1e5]
[[magnet.key]]
t = 1
[[magnet]]
kind = "uniform"
field = [0, 0, 100]
[[magnet.key]]
t = 1
)";

// An empty 1 m tank (blocks and magnets come from the tests).
const std::string kEmptyTank = R"(name = "e"
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[fluid]
spacing = 0.1
)";

// Runs `f`, which must throw CaseError; returns it.
template <class F>
CaseError expect_error(F f) {
  try {
    f();
  } catch (const CaseError& e) {
    return e;
  }
  ADD_FAILURE() << "no CaseError thrown";
  return CaseError("", 0, 0, "", "");
}

double brute_force_sphere(const FluidBlock& b, double s) {
  const long n = static_cast<long>(std::floor(2 * b.radius / s + 0.5));
  double count = 0;
  for (long i = 0; i < n; ++i)
    for (long j = 0; j < n; ++j)
      for (long k = 0; k < n; ++k) {
        const double x = (b.center[0] - b.radius) + (i + 0.5) * s - b.center[0];
        const double y = (b.center[1] - b.radius) + (j + 0.5) * s - b.center[1];
        const double z = (b.center[2] - b.radius) + (k + 0.5) * s - b.center[2];
        if (x * x + y * y + z * z <= b.radius * b.radius) ++count;
      }
  return count;
}

// ---- Example and default cases ----

TEST(Case, ExampleDamBreak) {
  const Case c = load_case(kSource + "/cases/dam_break.toml");
  EXPECT_EQ(c.name, "dam_break");
  EXPECT_EQ(c.source_path, kSource + "/cases/dam_break.toml");
  EXPECT_NE(c.source_text.find("name = \"dam_break\""), std::string::npos);
  ASSERT_EQ(c.fluid.blocks.size(), 1u);
  EXPECT_EQ(c.fluid.blocks[0].shape, FluidBlock::Shape::Box);
  EXPECT_DOUBLE_EQ(c.fluid.spacing, 0.0125);
  EXPECT_DOUBLE_EQ(c.domain.max[0], 0.75);
  EXPECT_EQ(c.sph.kernel, "wendland");
  EXPECT_EQ(c.output.fields.size(), 5u);
  const auto e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, 12 * 10 * 24);
  EXPECT_EQ(e.boundary, 64 * 14 * 34 - 60 * 10 * 30);
  EXPECT_LT(e.fluid + e.boundary, 20000);
}

TEST(Case, ExampleHydrostatic) {
  const Case c = load_case(kSource + "/cases/hydrostatic.toml");
  EXPECT_EQ(c.name, "hydrostatic");
  EXPECT_DOUBLE_EQ(c.time.end, 2.0);
  EXPECT_DOUBLE_EQ(c.sph.artificial_viscosity, 0.05);
  const auto e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, 16 * 16 * 24);
  EXPECT_EQ(e.boundary, 20 * 20 * 36 - 16 * 16 * 32);
  EXPECT_LT(e.fluid + e.boundary, 20000);
}

TEST(Case, ExampleDroplet) {
  const Case c = load_case(kSource + "/cases/droplet.toml");
  EXPECT_EQ(c.name, "droplet");
  ASSERT_EQ(c.fluid.blocks.size(), 1u);
  EXPECT_EQ(c.fluid.blocks[0].shape, FluidBlock::Shape::Sphere);
  EXPECT_DOUBLE_EQ(c.fluid.blocks[0].radius, 0.04);
  EXPECT_DOUBLE_EQ(c.fluid.surface_tension, 0.0728);
  EXPECT_EQ(c.gravity, (ferro::Vec3d{0, 0, 0}));
  EXPECT_EQ(c.output.format, "vtp");
  const auto e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, brute_force_sphere(c.fluid.blocks[0], c.fluid.spacing));
  EXPECT_NEAR(e.fluid, 4.0 / 3.0 * kPi * std::pow(0.04 / 0.005, 3), 0.05 * e.fluid);
  EXPECT_LT(e.fluid + e.boundary, 20000);
}

TEST(Case, DefaultCase) {
  const Case c = load_case_text(ferro::default_case_text(), "<embedded>");
  EXPECT_EQ(c.name, "default_spikes");
  EXPECT_EQ(c.source_path, "<embedded>");
  EXPECT_EQ(c.source_text, ferro::default_case_text());
  EXPECT_TRUE(c.output.dir.empty());
  EXPECT_DOUBLE_EQ(c.output.fps, 20);
  EXPECT_NEAR(c.time.end, 0.35, 1e-12);
  EXPECT_TRUE(c.spikes.enabled && c.surface.enabled && c.fieldlines.enabled);
  ASSERT_EQ(c.fluid.blocks.size(), 1u);
  const auto e = ferro::estimate_particles(c);
  EXPECT_GT(e.fluid, 1000);
  EXPECT_LE(e.fluid, 8000);
}

TEST(Case, DefaultsAreStructDefaults) {
  const Case c = load_case_text(
      "name = \"d\"\n[domain]\nmin = [0,0,0]\nmax = [1,1,1]\n[fluid]\nspacing = 0.1\n", "d.toml");
  const Case d;
  EXPECT_EQ(c.time.end, d.time.end);
  EXPECT_EQ(c.time.dt_max, d.time.dt_max);
  EXPECT_EQ(c.time.cfl, d.time.cfl);
  EXPECT_EQ(c.output.dir, d.output.dir);
  EXPECT_EQ(c.output.fps, d.output.fps);
  EXPECT_EQ(c.output.fields, d.output.fields);
  EXPECT_EQ(c.output.format, d.output.format);
  EXPECT_EQ(c.gravity, d.gravity);
  EXPECT_EQ(c.fluid.density, d.fluid.density);
  EXPECT_EQ(c.fluid.viscosity, d.fluid.viscosity);
  EXPECT_EQ(c.fluid.surface_tension, d.fluid.surface_tension);
  EXPECT_TRUE(c.fluid.blocks.empty());  // an empty fluid is a valid case
  EXPECT_EQ(c.sph.solver, d.sph.solver);
  EXPECT_EQ(c.sph.kernel, d.sph.kernel);
  EXPECT_EQ(c.sph.support, d.sph.support);
  EXPECT_EQ(c.sph.speed_of_sound, d.sph.speed_of_sound);
  EXPECT_EQ(c.sph.artificial_viscosity, d.sph.artificial_viscosity);
  EXPECT_EQ(c.sph.max_density_error, d.sph.max_density_error);
  EXPECT_EQ(c.sph.density_tolerance, d.sph.density_tolerance);
  EXPECT_EQ(c.sph.divergence_tolerance, d.sph.divergence_tolerance);
  EXPECT_EQ(c.sph.max_iterations, d.sph.max_iterations);
  EXPECT_EQ(c.sph.divergence_solve, d.sph.divergence_solve);
  EXPECT_DOUBLE_EQ(c.fluid.spacing, 0.1);
  EXPECT_TRUE(c.overrides.empty());
}

TEST(Case, AllKeysRead) {
  const Case c = load_case_text(R"(name = "all"
gravity = [1, 2, 3]
[time]
end = 2.5
dt_max = 2e-4
cfl = 0.25
[output]
dir = "out/x"
fps = 60
fields = ["id", "acceleration"]
format = "vtp"
[domain]
min = [-1, -2, -3]
max = [1, 2, 3]
[fluid]
spacing = 0.2
density = 1260
viscosity = 1.5
surface_tension = 0.06
[[fluid.block]]
shape = "box"
min = [-1, -1, -1]
max = [0, 0, 0]
velocity = [0.5, 0, -0.5]
[sph]
solver = "dfsph"
kernel = "wendland"
support = 3
speed_of_sound = 40
artificial_viscosity = 0.1
max_density_error = 0.02
density_tolerance = 2e-4
divergence_tolerance = 3e-3
max_iterations = 50
divergence_solve = false
)",
                                "all.toml");
  EXPECT_EQ(c.gravity, (ferro::Vec3d{1, 2, 3}));
  EXPECT_EQ(c.time.end, 2.5);
  EXPECT_EQ(c.time.dt_max, 2e-4);
  EXPECT_EQ(c.time.cfl, 0.25);
  EXPECT_EQ(c.output.dir, "out/x");
  EXPECT_EQ(c.output.fps, 60);
  EXPECT_EQ(c.output.fields, (std::vector<std::string>{"id", "acceleration"}));
  EXPECT_EQ(c.output.format, "vtp");
  EXPECT_EQ(c.domain.min, (ferro::Vec3d{-1, -2, -3}));
  EXPECT_EQ(c.fluid.density, 1260);
  EXPECT_EQ(c.fluid.viscosity, 1.5);
  EXPECT_EQ(c.fluid.surface_tension, 0.06);
  ASSERT_EQ(c.fluid.blocks.size(), 1u);
  EXPECT_EQ(c.fluid.blocks[0].velocity, (ferro::Vec3d{0.5, 0, -0.5}));
  EXPECT_EQ(c.sph.kernel, "wendland");
  EXPECT_EQ(c.sph.support, 3);
  EXPECT_EQ(c.sph.speed_of_sound, 40);
  EXPECT_EQ(c.sph.artificial_viscosity, 0.1);
  EXPECT_EQ(c.sph.max_density_error, 0.02);
  EXPECT_EQ(c.sph.solver, "dfsph");
  EXPECT_EQ(c.sph.density_tolerance, 2e-4);
  EXPECT_EQ(c.sph.divergence_tolerance, 3e-3);
  EXPECT_EQ(c.sph.max_iterations, 50);
  EXPECT_FALSE(c.sph.divergence_solve);
}

// DFSPH keys: wrong types and ranges fail at the value's file:line:col, unknown keys still fail.
TEST(Case, DfsphKeyErrors) {
  const std::pair<const char*, const char*> bad[] = {
      {"solver = \"iisph\"", "must be one of"},
      {"density_tolerance = 0", "must be in (0, 0.1]"},
      {"divergence_tolerance = 0.5", "must be in (0, 0.1]"},
      {"max_iterations = 1", "must be in [2, 100000]"},
      {"max_iterations = 2.5", "must be an integer"},
      {"divergence_solve = 1", "must be true or false"},
      {"density_tolerence = 1e-3", "unknown key"},
  };
  for (const auto& [line, msg] : bad) {
    SCOPED_TRACE(line);
    const std::string text = kBase + "[sph]\n" + line + "\n";
    const CaseError e = expect_error([&] { load_case_text(text, "s.toml"); });
    EXPECT_EQ(e.line, 15);
    const bool unknown = std::string(msg) == "unknown key";
    EXPECT_EQ(e.column, unknown ? 1 : int(std::string(line).find('=')) + 3) << e.what();
    EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("s.toml:15:"), std::string::npos) << e.what();
  }
}

TEST(Case, IntegerForFloat) {
  const Case c = load_case_text(
      "name = \"i\"\ngravity = [0, 0, -10]\n[time]\nend = 1\n[domain]\nmin = [0,0,0]\nmax = "
      "[2,2,2]\n"
      "[fluid]\nspacing = 1\ndensity = 1000\n",
      "i.toml");
  EXPECT_EQ(c.time.end, 1.0);
  EXPECT_EQ(c.fluid.spacing, 1.0);
  EXPECT_EQ(c.gravity[2], -10.0);
  EXPECT_EQ(c.domain.max, (ferro::Vec3d{2, 2, 2}));
}

TEST(Case, NanAndInfRejected) {
  for (const char* v : {"nan", "+nan", "-nan", "inf", "+inf", "-inf"}) {
    SCOPED_TRACE(v);
    const std::string text = kBase + "[sph]\nspeed_of_sound = " + v + "\n";
    const CaseError e = expect_error([&] { load_case_text(text, "n.toml"); });
    EXPECT_EQ(e.key, "sph.speed_of_sound");
    EXPECT_EQ(e.line, 15);
    EXPECT_EQ(e.column, 18);
    EXPECT_NE(e.message.find("must be finite"), std::string::npos) << e.what();
  }
}

// Every key of the loader's schema (io/case_schema.cpp, walked, not listed here) has a row in
// its own section's table in cases/README.md, and every row of those tables is a schema key:
// a key added to one and not the other fails.
namespace {
void schema_keys(const ferro::case_detail::Spec& s, const std::string& path,
                 std::set<std::pair<std::string, std::string>>& out) {
  for (const ferro::case_detail::Spec& c : s.children) {
    // A value is a row; so is an array of tables inside one ([[magnet.key]] is `key` of
    // [[magnet]]), while [[fluid.block]] and [[magnet]] have sections of their own.
    if (c.kind == ferro::case_detail::Kind::Value ||
        (c.kind == ferro::case_detail::Kind::TableArray &&
         s.kind == ferro::case_detail::Kind::TableArray))
      out.insert({path, std::string(c.name)});
    if (c.kind != ferro::case_detail::Kind::Value)
      schema_keys(c, path.empty() ? std::string(c.name) : path + "." + std::string(c.name), out);
  }
}
}  // namespace

TEST(Case, ReadmeTablesAreTheSchema) {
  std::ifstream in(kSource + "/cases/README.md");
  ASSERT_TRUE(in.good());
  std::set<std::pair<std::string, std::string>> documented, schema;
  schema_keys(ferro::case_detail::schema(), "", schema);
  bool in_reference = false, key_table = false;
  std::string section;  // "" top level, "fluid.block", ...; "-" outside a key table's section
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## Key reference", 0) == 0) in_reference = true;
    if (!in_reference) continue;
    if (line.rfind("### ", 0) == 0) {
      const size_t a = line.find("`["), b = line.find("]`");
      section = line.rfind("### Top level", 0) == 0 ? ""
                : (a != std::string::npos && b != std::string::npos)
                    ? line.substr(a + 1, b - a)  // "[x]" or "[[x.y]]"
                    : "-";
      while (!section.empty() && section.front() == '[') section.erase(0, 1);
      while (!section.empty() && section.back() == ']') section.pop_back();
      continue;
    }
    if (line.rfind("#### ", 0) == 0) section = "-";  // prose subsections (Bar magnet axes)
    // Only the rows of key tables (headed "| Key |"): "| `leaf` | type | ...".
    if (line.rfind("| ", 0) == 0 && line.rfind("| `", 0) != 0)  // a table's header row
      key_table = line.rfind("| Key ", 0) == 0;
    if (section == "-" || !key_table || line.rfind("| `", 0) != 0) continue;
    const size_t e = line.find('`', 3);
    const std::string leaf = line.substr(3, e - 3);
    documented.insert({section, leaf});
  }
  for (const auto& k : schema)
    EXPECT_TRUE(documented.count(k))
        << "cases/README.md has no row for " << k.first << "." << k.second;
  for (const auto& k : documented)
    EXPECT_TRUE(schema.count(k)) << "cases/README.md documents " << k.first << "." << k.second
                                 << ", which the loader does not accept";
  std::printf("%zu schema keys, %zu documented\n", schema.size(), documented.size());
  EXPECT_GT(schema.size(), 60u);
}

// cases/README.md documents every key the loader accepts, and the loader accepts each of them.
TEST(Case, ReadmeDocumentsEveryKey) {
  std::ifstream in(kSource + "/cases/README.md");
  ASSERT_TRUE(in.good());
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::pair<const char*, const char*> keys[] = {
      {"name", "\"n\""},
      {"gravity", "[0,0,-1]"},
      {"time.end", "2"},
      {"time.dt_max", "1e-4"},
      {"time.cfl", "0.3"},
      {"output.dir", "\"o\""},
      {"output.fps", "10"},
      {"output.fields", "[\"id\"]"},
      {"output.format", "\"vtp\""},
      {"domain.min", "[0,0,0]"},
      {"domain.max", "[1,1,1]"},
      {"fluid.spacing", "0.1"},
      {"fluid.density", "900"},
      {"fluid.viscosity", "0.1"},
      {"fluid.surface_tension", "0.07"},
      {"fluid.block[0].shape", "\"box\""},
      {"fluid.block[0].min", "[0,0,0]"},
      {"fluid.block[0].max", "[0.3,0.3,0.3]"},
      {"fluid.block[0].velocity", "[1,0,0]"},
      {"fluid.block[1].center", "[0.7,0.7,0.7]"},
      {"fluid.block[1].radius", "0.1"},
      {"sph.solver", "\"wcsph\""},
      {"sph.kernel", "\"wendland\""},
      {"sph.support", "3"},
      {"sph.speed_of_sound", "30"},
      {"sph.artificial_viscosity", "0.1"},
      {"sph.max_density_error", "0.01"},
      {"quality.preset", "\"final\""},
      {"sph.density_tolerance", "1e-4"},
      {"sph.divergence_tolerance", "1e-2"},
      {"sph.max_iterations", "20"},
      {"sph.divergence_solve", "false"},
  };
  for (const auto& [key, value] : keys) {
    SCOPED_TRACE(key);
    const std::string k = key;
    const std::string leaf = k.substr(k.find_last_of('.') + 1);
    EXPECT_NE(readme.find("| `" + leaf + "`"), std::string::npos);
    EXPECT_NO_THROW(load_case_text(kBase, "b.toml", {k + "=" + value}));
  }
  // Magnet keys, on a case with a dipole, a bar and a uniform field, one key each.
  const std::pair<const char*, const char*> magnet_keys[] = {
      {"magnet[0].kind", "\"dipole\""},
      {"magnet[0].name", "\"n\""},
      {"magnet[0].position", "[0.5,0.5,-0.4]"},
      {"magnet[0].moment", "[0,0,3]"},
      {"magnet[0].radius", "0.1"},
      {"magnet[1].size", "[0.1,0.2,0.3]"},
      {"magnet[1].magnetization", "[0,1e5,0]"},
      {"magnet[1].axis", "[1,0,0]"},
      {"magnet[2].field", "[0,0,1]"},
      {"magnet[0].key[0].t", "0.5"},
      {"magnet[0].key[0].position", "[0.5,0.5,-0.3]"},
      {"magnet[0].key[0].moment", "[0,0,1]"},
      {"magnet[1].key[0].magnetization", "[0,0,2e5]"},
      {"magnet[2].key[0].field", "[0,0,2]"},
      {"magnetics.susceptibility", "3"},
      {"magnetics.law", "\"linear\""},
      {"magnetics.saturation", "1e4"},
      {"magnetics.solver", "\"none\""},
      {"magnetics.tolerance", "1e-3"},
      {"magnetics.max_iterations", "50"},
      {"magnetics.update_every", "2"},
      {"magnetics.field_method", "\"all_pairs\""},
      {"magnetics.theta", "0.3"},
      {"fieldlines.seeds", "[[0.5,0.5,0.5]]"},
      {"fieldlines.count", "4"},
      {"fieldlines.length", "1"},
      {"fieldlines.bounds", "[[0,0,0],[1,1,1]]"},
      {"fieldlines.fps", "5"},
      {"fieldlines.grid", "[4,4,4]"},
  };
  for (const auto& [key, value] : magnet_keys) {
    SCOPED_TRACE(key);
    const std::string k = key;
    const std::string leaf = k.substr(k.find_last_of('.') + 1);
    EXPECT_NE(readme.find("| `" + leaf + "`"), std::string::npos);
    EXPECT_NO_THROW(load_case_text(kMagnetBase, "m.toml", {k + "=" + value}));
  }
  for (const char* field : {"\"H\"", "\"M\"", "\"magnetic_force\""})
    EXPECT_NE(readme.find(std::string("`") + field + "`"), std::string::npos) << field;
}

TEST(Case, EarliestUnknownKeyReported) {
  // toml++ keeps keys sorted; the error must still name the first one in the file.
  const CaseError e = expect_error([&] { load_case_text(kBase + "zeta = 1\n", "u.toml", {}); });
  EXPECT_EQ(e.key, "fluid.block[1].zeta");  // after the last header, so inside block 1
  const CaseError e2 =
      expect_error([&] { load_case_text("zeta = 1\nalpha = 2\n" + kBase, "u.toml"); });
  EXPECT_EQ(e2.key, "zeta");
  EXPECT_EQ(e2.line, 1);
  EXPECT_EQ(e2.column, 1);
}

// ---- Error format ----

TEST(Case, ErrorWhatFormat) {
  const CaseError e("cases/x.toml", 7, 10, "fluid.spacing", "must be > 0 (got -0.01)");
  EXPECT_STREQ(e.what(), "cases/x.toml:7:10: fluid.spacing: must be > 0 (got -0.01)");
  EXPECT_EQ(e.file, "cases/x.toml");
  EXPECT_EQ(e.line, 7);
  EXPECT_EQ(e.column, 10);
}

TEST(Case, ErrorFromFileHasFullWhat) {
  const std::string path = kBadDir + "/negative_spacing.toml";
  const CaseError e = expect_error([&] { load_case(path); });
  EXPECT_EQ(std::string(e.what()), path + ":9:11: fluid.spacing: must be > 0 (got -0.01)");
}

TEST(Case, MissingFile) {
  const std::string path = kSource + "/tests/bad_cases/does_not_exist.toml";
  const CaseError e = expect_error([&] { load_case(path); });
  EXPECT_EQ(e.file, path);
  EXPECT_EQ(e.line, 1);
  EXPECT_EQ(e.column, 1);
  EXPECT_EQ(e.key, "<file>");
  EXPECT_NE(e.message.find("cannot read"), std::string::npos);
  EXPECT_NE(e.message.find("No such file"), std::string::npos) << e.message;
}

TEST(Case, DirectoryIsUnreadable) {
  const CaseError e = expect_error([&] { load_case(kBadDir); });
  EXPECT_EQ(e.key, "<file>");
  EXPECT_NE(e.message.find("cannot read"), std::string::npos);
}

// ---- The bad-case corpus: one expectation per file ----

struct Bad {
  const char* file;
  int line, col;
  const char* key;
  const char* substring;
};

const Bad kBadCases[] = {
    {"syntax_error.toml", 10, 16, "<syntax>", "expected a comment or whitespace"},
    {"duplicate_key.toml", 11, 11, "<syntax>", "cannot redefine existing"},
    {"unknown_key_top.toml", 3, 1, "gravty", "unknown key (did you mean 'gravity'?)"},
    {"unknown_key_nested.toml", 12, 1, "sph.kernal", "unknown key (did you mean 'kernel'?)"},
    {"unknown_key_block.toml", 13, 1, "fluid.block[0].centre", "unknown key"},
    {"wrong_type_string.toml", 5, 7, "time.end", "must be a number (got string \"1.0\")"},
    {"wrong_type_vec2.toml", 6, 7, "domain.max", "must be an array of 3 numbers"},
    {"wrong_type_element.toml", 3, 18, "gravity[2]", "must be a number (got string \"down\")"},
    {"negative_spacing.toml", 9, 11, "fluid.spacing", "must be > 0 (got -0.01)"},
    {"zero_density.toml", 10, 11, "fluid.density", "must be > 0 (got 0)"},
    {"nan_value.toml", 10, 13, "fluid.viscosity", "must be finite (got nan)"},
    {"inf_value.toml", 3, 18, "gravity[2]", "must be finite (got -inf)"},
    {"negative_viscosity.toml", 10, 13, "fluid.viscosity", "must be >= 0 (got -0.001)"},
    {"ambient_pressure_negative.toml", 10, 20, "fluid.ambient_pressure",
     "must be in [0, 1e7] Pa (got -5)"},
    {"blocks_overlap_compressed.toml", 15, 1, "fluid.block[1]",
     "starts 27.0% denser than fluid.density where it meets fluid.block[0]"},
    {"surface_tension_uncalibrated_support.toml", 13, 11, "sph.support",
     "with fluid.surface_tension > 0 must be in [2, 3] spacings"},
    {"domain_min_ge_max.toml", 6, 7, "domain.max", "must be > domain.min on every axis (y:"},
    {"block_outside_domain.toml", 13, 7, "fluid.block[0].max",
     "is not inside the domain [0, 0, 0]..[1, 1, 1] (z: 1.5 > 1)"},
    {"box_min_ge_max.toml", 14, 7, "fluid.block[0].max", "must be > min on every axis (x:"},
    {"sphere_outside_domain.toml", 13, 10, "fluid.block[0].center",
     "not inside the domain [0, 0, 0]..[1, 1, 1] (z: -0.1 < 0)"},
    {"sphere_negative_radius.toml", 14, 10, "fluid.block[0].radius", "must be > 0 (got -0.1)"},
    {"sphere_key_on_box.toml", 14, 1, "fluid.block[0].radius", "not a key of shape = \"box\""},
    {"unknown_shape.toml", 12, 9, "fluid.block[0].shape", "(got \"cylinder\")"},
    {"block_not_array.toml", 11, 1, "fluid.block", "must be an array of tables"},
    {"unknown_kernel.toml", 12, 10, "sph.kernel", "must be one of \"cubic\", \"wendland\""},
    {"unknown_solver.toml", 12, 10, "sph.solver",
     "must be one of \"wcsph\", \"dfsph\" (got \"iisph\")"},
    {"support_out_of_range.toml", 12, 11, "sph.support", "must be in [1.2, 4]"},
    {"unknown_field.toml", 5, 23, "output.fields[1]", "(got \"vorticity\")"},
    {"unknown_format.toml", 5, 10, "output.format", "must be one of \"vtu\", \"vtp\""},
    {"too_many_particles.toml", 9, 11, "fluid.spacing",
     "would create 1e+18 particles (1e+18 fluid + 12000048000000 boundary), more than the limit"},
    {"negative_end.toml", 5, 7, "time.end", "must be >= 0 (got -1)"},
    {"dt_max_zero.toml", 5, 10, "time.dt_max", "must be > 0 (got 0)"},
    {"fps_zero.toml", 5, 7, "output.fps", "must be > 0 (got 0)"},
    {"missing_name.toml", 1, 1, "name", "missing required key"},
    {"missing_domain_max.toml", 4, 1, "domain.max", "missing required key"},
    {"missing_spacing.toml", 8, 1, "fluid.spacing", "missing required key"},
    {"non_ascii_outside_strings.toml", 20, 9, "<syntax>", "character U+0499 cannot be read"},
    {"empty_key.toml", 2, 1, "\"\"", "unknown key"},
    {"non_ascii_after_stray_quote.toml", 2, 24, "<syntax>", "character U+FEEF cannot be read"},
    {"magnet_unknown_kind.toml", 12, 8, "magnet[0].kind",
     "must be one of \"dipole\", \"bar\", \"uniform\" (got \"horseshoe\")"},
    {"magnet_key_of_other_kind.toml", 15, 1, "magnet[0].size",
     "not a key of kind = \"dipole\" (dipole: position, moment, radius, name, key)"},
    {"magnet_keys_out_of_order.toml", 21, 5, "magnet[0].key[1].t",
     "must be > magnet[0].key[0].t = 0.5 (keys must be in strictly increasing t)"},
    {"magnet_key_negative_t.toml", 16, 5, "magnet[0].key[0].t", "must be >= 0 (got -1)"},
    {"magnet_bar_zero_size.toml", 14, 8, "magnet[0].size", "must be > 0 on every axis (y: 0 <= 0)"},
    {"magnet_too_many.toml", 20, 3, "magnet[16]", "at most 16 magnets (the case has 17)"},
    {"magnet_dipole_overlaps_block.toml", 11, 1, "fluid.block[0]",
     "overlaps magnet[0] (dipole) body; the fluid must start outside every magnet"},
    {"magnet_bar_overlaps_sphere.toml", 11, 1, "fluid.block[0]",
     "overlaps magnet[1] (bar \"north\") body; the fluid must start outside every magnet"},
    {"magnetics_langevin_no_saturation.toml", 15, 1, "magnetics.saturation",
     "missing required key"},
    {"magnetics_max_iterations_float.toml", 16, 18, "magnetics.max_iterations",
     "must be an integer (got float 2.5)"},
    {"quality_unknown_preset.toml", 5, 10, "quality.preset", "must be one of \"preview\""},
    {"magnetics_unknown_solver.toml", 16, 10, "magnetics.solver",
     "must be one of \"none\", \"jacobi\", \"cg\", \"gauss-seidel\" (got \"sor\")"},
    {"magnetics_unknown_force.toml", 16, 9, "magnetics.force",
     "must be one of \"kelvin\", \"traction\" (got \"maxwell\")"},
    {"fieldlines_without_magnet.toml", 11, 1, "fieldlines", "needs at least one [[magnet]]"},
    {"spikes_without_surface_tension.toml", 15, 1, "spikes", "needs fluid.surface_tension > 0"},
    {"spikes_bad_method.toml", 17, 10, "spikes.method",
     "must be one of \"dynamic\", \"fixed\", \"physical\" (got \"static\")"},
    {"spikes_physical_seed_key.toml", 19, 1, "spikes.beta",
     "is a seed setting; method = \"physical\" has no seeds"},
    {"spikes_physical_coarse.toml", 10, 11, "fluid.spacing",
     "needs at least 4 spacings, so the spacing must be <= 0.002494 m (got 0.003)"},
    {"spikes_physical_gravity.toml", 3, 11, "gravity",
     "method = \"physical\" needs gravity along -z"},
    {"spikes_physical_kelvin.toml", 18, 10, "spikes.method",
     "needs magnetics.force = \"traction\""},
    {"spikes_physical_solver_none.toml", 18, 10, "magnetics.solver",
     "needs the fluid's own field (a solver other than \"none\")"},
    {"surface_smoothing_out_of_range.toml", 13, 13, "surface.smoothing",
     "must be in [0, 1] (got 1.5)"},
    {"fieldlines_bounds_min_ge_max.toml", 16, 22, "fieldlines.bounds[1]",
     "must be > fieldlines.bounds[0] on every axis (y: max 0 <= min 0)"},
    {"output_field_h_without_magnet.toml", 12, 23, "output.fields[1]",
     "\"H\" needs at least one [[magnet]]"},
    {"output_mesh_unknown.toml", 5, 8, "output.mesh",
     "must be one of \"none\", \"ply\", \"obj\" (got \"fbx\")"},
    {"output_mesh_without_surface.toml", 5, 8, "output.mesh", "the case needs a [surface] section"},
    {"view_up_along_sight.toml", 14, 6, "view.up", "must not be zero or along the line of sight"},
    {"view_angle_out_of_range.toml", 14, 14, "view.view_angle",
     "must be in (1, 120) degrees (got 1.7e+02)"},
};

TEST(Case, BadCaseCorpus) {
  for (const Bad& b : kBadCases) {
    SCOPED_TRACE(b.file);
    const std::string path = kBadDir + "/" + b.file;
    const CaseError e = expect_error([&] { load_case(path); });
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(e.line, b.line) << e.what();
    EXPECT_EQ(e.column, b.col) << e.what();
    EXPECT_EQ(e.key, b.key) << e.what();
    EXPECT_NE(e.message.find(b.substring), std::string::npos) << e.what();
    const std::string prefix =
        path + ":" + std::to_string(b.line) + ":" + std::to_string(b.col) + ": " + b.key + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
  }
}

// Every file in the corpus has an expectation above, and every expectation has its file.
TEST(Case, BadCaseCorpusIsComplete) {
  std::set<std::string> on_disk, expected;
  for (const auto& entry : std::filesystem::directory_iterator(kBadDir))
    if (entry.path().extension() == ".toml") on_disk.insert(entry.path().filename().string());
  for (const Bad& b : kBadCases) expected.insert(b.file);
  EXPECT_EQ(on_disk, expected);
  EXPECT_GE(on_disk.size(), 20u);
}

// ---- --set overrides ----

TEST(Case, OverridesApplied) {
  const std::vector<std::string> ov = {
      "time.end=0.5",
      "output.fields=[\"velocity\"]",
      "name=\"x\"",
      "sph.kernel=wendland",  // bare word: a string
      "fluid.block[0].min=[0.1,0.1,0.1]",
      "fluid.block[1].radius = 0.25",
      "output.dir=runs/a-b",
      "gravity=[0,0,-1]",
  };
  const Case c = load_case_text(kBase, "b.toml", ov);
  EXPECT_EQ(c.time.end, 0.5);
  EXPECT_EQ(c.output.fields, std::vector<std::string>{"velocity"});
  EXPECT_EQ(c.name, "x");
  EXPECT_EQ(c.sph.kernel, "wendland");
  EXPECT_EQ(c.fluid.blocks[0].min, (ferro::Vec3d{0.1, 0.1, 0.1}));
  EXPECT_EQ(c.fluid.blocks[1].radius, 0.25);
  EXPECT_EQ(c.output.dir, "runs/a-b");
  EXPECT_EQ(c.gravity[2], -1);
  EXPECT_EQ(c.overrides, ov);
  EXPECT_EQ(c.source_text, kBase);  // the text as read, before overrides
}

TEST(Case, OverridesApplyInOrderAndReplaceArrays) {
  const Case c = load_case_text(
      kBase, "b.toml",
      {"time.end=3", "time.end=4",
       "fluid.block=[{shape=\"sphere\", center=[0.5,0.5,0.5], radius=0.1}]", "time={cfl=0.2}"});
  EXPECT_EQ(c.time.end, Case{}.time.end);  // the whole [time] table was replaced last
  EXPECT_EQ(c.time.cfl, 0.2);
  ASSERT_EQ(c.fluid.blocks.size(), 1u);
  EXPECT_EQ(c.fluid.blocks[0].shape, FluidBlock::Shape::Sphere);
}

TEST(Case, OverrideCreatesMissingTable) {
  const Case c = load_case_text(kBase, "b.toml", {"sph.support=3", "output.format=vtp"});
  EXPECT_EQ(c.sph.support, 3);
  EXPECT_EQ(c.output.format, "vtp");
}

struct BadSet {
  const char* set;
  int col;
  const char* key;
  const char* substring;
};

const BadSet kBadOverrides[] = {
    {"time.endd=1", 1, "time.endd", "unknown key (did you mean 'end'?)"},
    {"magnet[0].moment=[0,0,2]", 1, "magnet[0]",
     "index 0 out of range (the case has 0 magnet entries)"},
    {"magnet=[{kind=\"dipole\", moment=[0,0,1], colour=1}]", 41, "magnet[0].colour", "unknown key"},
    {"fieldlines.count=3", 1, "fieldlines", "needs at least one [[magnet]]"},
    {"output.fields=[\"magnetic_force\"]", 16, "output.fields[0]",
     "\"magnetic_force\" needs at least one [[magnet]]"},
    {"fluid.blok[0].min=[0,0,0]", 1, "fluid.blok", "unknown key"},
    {"fluid.block[0].colour=1", 1, "fluid.block[0].colour", "unknown key"},
    {"time.end=\"abc\"", 10, "time.end", "must be a number (got string \"abc\")"},
    {"time.end=abc", 10, "time.end", "must be a number (got string \"abc\")"},
    {"domain.max=[1,1]", 12, "domain.max", "must be an array of 3 numbers"},
    {"fluid.spacing=[1,2", 19, "fluid.spacing", "Error while parsing array"},
    {"fluid.block[5].min=[0,0,0]", 1, "fluid.block[5]", "index 5 out of range (the case has 2"},
    {"fluid.block[2]={min=[0,0,0], max=[1,1,1]}", 1, "fluid.block[2]", "index 2 out of range"},
    {"fluid.block.min=[0,0,0]", 1, "fluid.block.min", "address an element as fluid.block[N]"},
    {"fluid.block[0].max=[0.5,0.5,1.5]", 20, "fluid.block[0].max",
     "not inside the domain [0, 0, 0]..[1, 1, 1] (z: 1.5 > 1)"},
    {"fluid.block[1].radius=0.5", 23, "fluid.block[1].radius", "not inside the domain"},
    {"time.end=nan", 10, "time.end", "must be finite (got nan)"},
    {"  output.fps = 0", 16, "output.fps", "must be > 0 (got 0)"},
    {"sph.kernel=gauss", 12, "sph.kernel", "(got \"gauss\")"},
    {"time={end=1, foo=2}", 14, "time.foo", "unknown key"},
    {"time.end", 1, "time.end", "expected key=value"},
    {"time.end=", 10, "time.end", "missing value"},
    {"=1", 1, "<set>", "missing key"},
    {"time..end=1", 1, "time..end", "malformed key"},
    {"time.end=1\nx=2", 10, "time.end", "single TOML value"},
    {"fluid.spacing=1e-5", 15, "fluid.spacing", "more than the limit of 50000000"},
};

TEST(Case, OverrideErrors) {
  for (const BadSet& b : kBadOverrides) {
    SCOPED_TRACE(b.set);
    const CaseError e = expect_error([&] { load_case_text(kBase, "b.toml", {b.set}); });
    EXPECT_EQ(e.file, "--set") << e.what();
    EXPECT_EQ(e.line, 1) << e.what();
    EXPECT_EQ(e.column, b.col) << e.what();
    EXPECT_EQ(e.key, b.key) << e.what();
    EXPECT_NE(e.message.find(b.substring), std::string::npos) << e.what();
  }
}

// An override can also make a value from the file wrong; that error points into the file.
TEST(Case, OverrideErrorAgainstFileNode) {
  const CaseError e =
      expect_error([&] { load_case_text(kBase, "b.toml", {"domain.max=[0.4,1,1]"}); });
  EXPECT_EQ(e.file, "b.toml");
  EXPECT_EQ(e.line, 9);  // block 0 max
  EXPECT_EQ(e.column, 7);
  EXPECT_EQ(e.key, "fluid.block[0].max");
}

// ---- Magnets, [magnetics], [fieldlines] ----

}  // namespace

namespace {

using ferro::MagnetSpec;
using ferro::Vec3d;

std::string vec_text(const Vec3d& v) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g, %.17g]", v[0], v[1], v[2]);
  return buf;
}

TEST(Case, MagnetsFullCase) {
  const Case c = load_case_text(R"(name = "mag"
[output]
fields = ["velocity", "H", "M", "magnetic_force"]
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[fluid]
spacing = 0.1
[[fluid.block]]
min = [0, 0, 0]
max = [1, 1, 0.3]

[[magnet]]
kind = "dipole"
moment = [0, 0, 5]
position = [0.5, 0.5, -0.2]

[[magnet]]
kind = "dipole"
name = "ball"
position = [0.5, 0.5, 0.8]
moment = [1, 0, 0]
radius = 0.05
[[magnet.key]]
t = 0
[[magnet.key]]
t = 0.5
position = [0.5, 0.5, 0.7]
[[magnet.key]]
t = 2
moment = [0, 1, 0]

[[magnet]]
kind = "bar"
position = [0.2, 0.2, 0.6]
size = [0.1, 0.2, 0.3]
magnetization = [3e5, 0, 4e5]
[[magnet.key]]
t = 1
magnetization = [0, 0, 5e5]
position = [0.2, 0.3, 0.6]

[[magnet]]
kind = "bar"
position = [0.8, 0.8, 0.6]
size = [0.1, 0.1, 0.1]
magnetization = [0, 0, 0]

[[magnet]]
kind = "bar"
position = [0.8, 0.2, 0.6]
size = [0.1, 0.1, 0.1]
magnetization = [1e5, 0, 0]
axis = [0, 0, -2]

[[magnet]]
kind = "uniform"
field = [0, 0, 1000]
[[magnet.key]]
t = 3
field = [0, 0, 2000]

[magnetics]
susceptibility = 2.5
law = "langevin"
saturation = 3e4
solver = "gauss-seidel"
tolerance = 1e-6
max_iterations = 1e3
update_every = 4
field_method = "all_pairs"

[fieldlines]
seeds = [[0.5, 0.5, 0.5], [0.1, 0.2, 0.3]]
count = 12
length = 2.5
bounds = [[-1, -1, -1], [2, 2, 2]]
fps = 10
grid = [8, 9, 10]
)",
                                "mag.toml");
  EXPECT_EQ(c.output.fields, (std::vector<std::string>{"velocity", "H", "M", "magnetic_force"}));
  ASSERT_EQ(c.magnets.size(), 6u);
  const MagnetSpec d;  // struct defaults

  const MagnetSpec& m0 = c.magnets[0];
  EXPECT_EQ(m0.kind, MagnetSpec::Kind::Dipole);
  EXPECT_EQ(m0.name, "");
  EXPECT_EQ(m0.position, (Vec3d{0.5, 0.5, -0.2}));
  EXPECT_EQ(m0.moment, (Vec3d{0, 0, 5}));
  EXPECT_EQ(m0.radius, 0);  // a point dipole
  EXPECT_TRUE(m0.keys.empty());

  const MagnetSpec& m1 = c.magnets[1];
  EXPECT_EQ(m1.name, "ball");
  EXPECT_EQ(m1.radius, 0.05);
  ASSERT_EQ(m1.keys.size(), 3u);
  EXPECT_EQ(m1.keys[0].t, 0);
  EXPECT_FALSE(m1.keys[0].position);  // values a key leaves out stay unset
  EXPECT_FALSE(m1.keys[0].moment);
  EXPECT_EQ(m1.keys[1].t, 0.5);
  ASSERT_TRUE(m1.keys[1].position);
  EXPECT_EQ(*m1.keys[1].position, (Vec3d{0.5, 0.5, 0.7}));
  EXPECT_FALSE(m1.keys[1].moment);
  EXPECT_EQ(m1.keys[2].t, 2);
  EXPECT_FALSE(m1.keys[2].position);
  ASSERT_TRUE(m1.keys[2].moment);
  EXPECT_EQ(*m1.keys[2].moment, (Vec3d{0, 1, 0}));
  EXPECT_FALSE(m1.keys[2].magnetization);
  EXPECT_FALSE(m1.keys[2].field);

  const MagnetSpec& m2 = c.magnets[2];
  EXPECT_EQ(m2.kind, MagnetSpec::Kind::Bar);
  EXPECT_EQ(m2.size, (Vec3d{0.1, 0.2, 0.3}));
  EXPECT_EQ(m2.magnetization, (Vec3d{3e5, 0, 4e5}));
  EXPECT_NEAR(m2.axis[0], 0.6, 1e-15);  // default axis: along the magnetization, normalised
  EXPECT_EQ(m2.axis[1], 0);
  EXPECT_NEAR(m2.axis[2], 0.8, 1e-15);
  ASSERT_EQ(m2.keys.size(), 1u);
  EXPECT_EQ(*m2.keys[0].magnetization, (Vec3d{0, 0, 5e5}));
  EXPECT_EQ(*m2.keys[0].position, (Vec3d{0.2, 0.3, 0.6}));
  EXPECT_FALSE(m2.keys[0].moment);

  EXPECT_EQ(c.magnets[3].axis, (Vec3d{0, 0, 1}));   // zero magnetization: +z
  EXPECT_EQ(c.magnets[4].axis, (Vec3d{0, 0, -1}));  // given axis, normalised
  EXPECT_EQ(c.magnets[4].magnetization, (Vec3d{1e5, 0, 0}));

  const MagnetSpec& m5 = c.magnets[5];
  EXPECT_EQ(m5.kind, MagnetSpec::Kind::Uniform);
  EXPECT_EQ(m5.field, (Vec3d{0, 0, 1000}));
  EXPECT_EQ(m5.position, d.position);
  ASSERT_EQ(m5.keys.size(), 1u);
  EXPECT_EQ(*m5.keys[0].field, (Vec3d{0, 0, 2000}));

  EXPECT_EQ(c.magnetics.susceptibility, 2.5);
  EXPECT_EQ(c.magnetics.law, "langevin");
  EXPECT_EQ(c.magnetics.saturation, 3e4);
  EXPECT_EQ(c.magnetics.solver, "gauss-seidel");
  EXPECT_EQ(c.magnetics.tolerance, 1e-6);
  EXPECT_EQ(c.magnetics.max_iterations, 1000);  // 1e3: a float with an integral value
  EXPECT_EQ(c.magnetics.update_every, 4);
  EXPECT_EQ(c.magnetics.field_method, "all_pairs");

  EXPECT_TRUE(c.fieldlines.enabled);
  EXPECT_EQ(c.fieldlines.seeds, (std::vector<Vec3d>{{0.5, 0.5, 0.5}, {0.1, 0.2, 0.3}}));
  EXPECT_EQ(c.fieldlines.count, 12);
  EXPECT_EQ(c.fieldlines.length, 2.5);
  ASSERT_TRUE(c.fieldlines.bounds);
  EXPECT_EQ((*c.fieldlines.bounds)[0], (Vec3d{-1, -1, -1}));
  EXPECT_EQ((*c.fieldlines.bounds)[1], (Vec3d{2, 2, 2}));
  EXPECT_EQ(c.fieldlines.fps, 10);
  EXPECT_EQ(c.fieldlines.grid, (std::array<int, 3>{8, 9, 10}));
}

TEST(Case, MagneticsAndFieldLinesDefaults) {
  const Case none = load_case_text(kBase, "b.toml");
  const Case d;
  EXPECT_TRUE(none.magnets.empty());
  EXPECT_FALSE(none.fieldlines.enabled);
  EXPECT_EQ(none.magnetics.susceptibility, d.magnetics.susceptibility);
  EXPECT_EQ(none.magnetics.law, d.magnetics.law);
  EXPECT_EQ(none.magnetics.saturation, d.magnetics.saturation);
  EXPECT_EQ(none.magnetics.solver, "cg");
  EXPECT_EQ(none.magnetics.tolerance, d.magnetics.tolerance);
  EXPECT_EQ(none.magnetics.max_iterations, d.magnetics.max_iterations);
  EXPECT_EQ(none.magnetics.update_every, d.magnetics.update_every);
  EXPECT_EQ(none.magnetics.field_method, d.magnetics.field_method);
  // An empty [fieldlines] table enables field lines with every default.
  const Case c = load_case_text(kMagnetBase + "[fieldlines]\n", "m.toml");
  EXPECT_TRUE(c.fieldlines.enabled);
  EXPECT_TRUE(c.fieldlines.seeds.empty());
  EXPECT_EQ(c.fieldlines.count, d.fieldlines.count);
  EXPECT_EQ(c.fieldlines.length, d.fieldlines.length);
  EXPECT_FALSE(c.fieldlines.bounds);
  EXPECT_EQ(c.fieldlines.fps, d.fieldlines.fps);
  EXPECT_EQ(c.fieldlines.grid, d.fieldlines.grid);
  // --set creates the table and so enables field lines too.
  EXPECT_TRUE(load_case_text(kMagnetBase, "m.toml", {"fieldlines.count=0"}).fieldlines.enabled);
  EXPECT_FALSE(load_case_text(kMagnetBase, "m.toml").fieldlines.enabled);
}

TEST(Case, MagnetOverrides) {
  const Case c = load_case_text(
      kMagnetBase, "m.toml",
      {"magnet[0].key[0].t=2", "magnet[0].key[0].position=[0.5,0.5,-1]", "magnet[1].axis=[0,3,0]",
       "magnet[2].key[0].field=[1,2,3]", "magnetics.solver=jacobi", "fieldlines.grid=[2,2,2]"});
  EXPECT_EQ(c.magnets[0].keys[0].t, 2);
  EXPECT_EQ(*c.magnets[0].keys[0].position, (Vec3d{0.5, 0.5, -1}));
  EXPECT_EQ(c.magnets[1].axis, (Vec3d{0, 1, 0}));
  EXPECT_EQ(*c.magnets[2].keys[0].field, (Vec3d{1, 2, 3}));
  EXPECT_EQ(c.magnetics.solver, "jacobi");
  EXPECT_EQ(c.fieldlines.grid, (std::array<int, 3>{2, 2, 2}));

  // The second key of a magnet, through --set.
  const std::string two_keys = kEmptyTank + R"(
[[magnet]]
kind = "dipole"
moment = [0, 0, 1]
position = [0.5, 0.5, -0.5]
[[magnet.key]]
t = 1
[[magnet.key]]
t = 1.5
)";
  const Case k = load_case_text(two_keys, "k.toml", {"magnet[0].key[1].t=2"});
  ASSERT_EQ(k.magnets[0].keys.size(), 2u);
  EXPECT_EQ(k.magnets[0].keys[1].t, 2);
  // ... with the same validation: now out of order.
  const CaseError e =
      expect_error([&] { load_case_text(two_keys, "k.toml", {"magnet[0].key[1].t=0.5"}); });
  EXPECT_EQ(e.file, "--set");
  EXPECT_EQ(e.column, 20);
  EXPECT_EQ(e.key, "magnet[0].key[1].t");
  EXPECT_NE(e.message.find("strictly increasing"), std::string::npos) << e.what();
  // A magnet added to a case without one.
  const Case a = load_case_text(kBase, "b.toml", {"magnet=[{kind=\"uniform\", field=[0,0,5]}]"});
  ASSERT_EQ(a.magnets.size(), 1u);
  EXPECT_EQ(a.magnets[0].field, (Vec3d{0, 0, 5}));
}

const BadSet kBadMagnetOverrides[] = {
    {"magnet[3].kind=bar", 1, "magnet[3]", "index 3 out of range (the case has 3 magnet entries)"},
    {"magnet[0].key[1].t=2", 1, "magnet[0].key[1]", "index 1 out of range"},
    {"magnet[0].key[0].tt=2", 1, "magnet[0].key[0].tt", "unknown key (did you mean 't'?)"},
    {"magnet[0].kind=bars", 16, "magnet[0].kind", "(got \"bars\")"},
    {"magnet[0].size=[1,1,1]", 16, "magnet[0].size", "not a key of kind = \"dipole\""},
    {"magnet[2].position=[1,1,1]", 20, "magnet[2].position",
     "not a key of kind = \"uniform\" (uniform: field, name, key)"},
    {"magnet[1].key[0].moment=[1,1,1]", 25, "magnet[1].key[0].moment",
     "not a key of a [[magnet.key]] of kind = \"bar\" (bar keys: t, position, magnetization)"},
    {"magnet[2].key[0].position=[1,1,1]", 27, "magnet[2].key[0].position",
     "(uniform keys: t, field)"},
    {"magnet[0].key[0].field=[1,1,1]", 24, "magnet[0].key[0].field",
     "(dipole keys: t, position, moment)"},
    {"magnet[0].radius=-1", 18, "magnet[0].radius", "must be >= 0"},
    {"magnet[1].axis=[0,0,0]", 16, "magnet[1].axis", "must be a nonzero vector"},
    {"magnet[1].size=[0.1,0.1,-1]", 16, "magnet[1].size", "(z: -1 <= 0)"},
    {"magnet[0].moment=1", 18, "magnet[0].moment", "must be an array of 3 numbers"},
    {"magnet[0].name=1", 16, "magnet[0].name", "must be a string"},
    {"magnet[0].key[0].t=-0.5", 20, "magnet[0].key[0].t", "must be >= 0 (got -0.5)"},
    {"magnet={kind=\"dipole\"}", 8, "magnet", "must be an array of tables ([[magnet]])"},
    {"magnet[0].key=1", 15, "magnet[0].key", "must be an array of tables ([[magnet.key]])"},
    {"magnet[0]={kind=\"dipole\"}", 11, "magnet[0].moment", "missing required key"},
    {"magnet[1]={kind=\"bar\", size=[1,1,1]}", 11, "magnet[1].magnetization",
     "missing required key"},
    {"magnet[2]={kind=\"uniform\"}", 11, "magnet[2].field", "missing required key"},
    {"magnet[0]={moment=[0,0,1]}", 11, "magnet[0].kind", "missing required key"},
    {"magnetics.susceptibility=0", 26, "magnetics.susceptibility", "must be in (0, 1000]"},
    {"magnetics.susceptibility=1001", 26, "magnetics.susceptibility", "must be in (0, 1000]"},
    {"magnetics.law=froehlich", 15, "magnetics.law", "must be one of \"linear\", \"langevin\""},
    {"magnetics.law=langevin", 1, "magnetics.saturation", "missing required key"},
    {"magnetics.saturation=0", 22, "magnetics.saturation", "must be > 0 (got 0)"},
    {"magnetics.tolerance=0", 21, "magnetics.tolerance", "must be in (0, 0.5]"},
    {"magnetics.tolerance=0.6", 21, "magnetics.tolerance", "must be in (0, 0.5]"},
    {"magnetics.max_iterations=0", 26, "magnetics.max_iterations", "must be in [1, 100000]"},
    {"magnetics.max_iterations=100001", 26, "magnetics.max_iterations", "(got 100001)"},
    {"magnetics.max_iterations=\"10\"", 26, "magnetics.max_iterations",
     "must be an integer (got string \"10\")"},
    {"magnetics.max_iterations=1e30", 26, "magnetics.max_iterations", "magnitude <= 2^53"},
    {"magnetics.update_every=0", 24, "magnetics.update_every", "must be >= 1 (got 0)"},
    {"magnetics.update_every=1e10", 24, "magnetics.update_every", "must be <= 2147483647"},
    {"magnetics.field_method=fmm", 24, "magnetics.field_method",
     "must be one of \"all_pairs\", \"tree\""},
    {"magnetics.theta=0", 17, "magnetics.theta", "must be in (0, 1] (got 0)"},
    {"magnetics.theta=1.5", 17, "magnetics.theta", "must be in (0, 1] (got 1.5)"},
    {"magnetics=1", 11, "magnetics", "must be a table"},
    {"fieldlines=1", 12, "fieldlines", "must be a table"},
    {"fieldlines.count=-1", 18, "fieldlines.count", "must be in [0, 10000] (got -1)"},
    {"fieldlines.count=10001", 18, "fieldlines.count", "must be in [0, 10000]"},
    {"fieldlines.count=2.5", 18, "fieldlines.count", "must be an integer (got float 2.5)"},
    {"fieldlines.length=-1", 19, "fieldlines.length", "must be >= 0"},
    {"fieldlines.fps=-1", 16, "fieldlines.fps", "must be >= 0"},
    {"fieldlines.seeds=[1,2,3]", 19, "fieldlines.seeds[0]", "must be an array of 3 numbers"},
    {"fieldlines.seeds=[[1,2,3],[1,2]]", 27, "fieldlines.seeds[1]",
     "must be an array of 3 numbers"},
    {"fieldlines.seeds=1", 18, "fieldlines.seeds", "must be an array of points"},
    {"fieldlines.bounds=[[0,0,0]]", 19, "fieldlines.bounds", "must be an array of 2 points"},
    {"fieldlines.bounds=[[0,0,0],[1,1,0]]", 28, "fieldlines.bounds[1]",
     "must be > fieldlines.bounds[0] on every axis (z: max 0 <= min 0)"},
    {"fieldlines.grid=[10,10]", 17, "fieldlines.grid", "must be an array of 3 integers"},
    {"fieldlines.grid=[10,10,1.5]", 24, "fieldlines.grid[2]", "must be an integer"},
    {"fieldlines.grid=[10,-1,10]", 21, "fieldlines.grid[1]", "must be >= 0 (got -1)"},
    {"fieldlines.grid=[0,10,10]", 17, "fieldlines.grid",
     "must be all 0 (no field grid) or all >= 2 points per axis (got [0, 10, 10])"},
    {"fieldlines.grid=[1,1,1]", 17, "fieldlines.grid", "all >= 2"},
    {"fieldlines.grid=[1000,1000,21]", 17, "fieldlines.grid",
     "a grid of 21000000 points [1000, 1000, 21] is more than the limit of 20000000"},
    {"output.fields=[\"H\",\"h\"]", 20, "output.fields[1]", "(got \"h\")"},
    {"output.fields=[\"M\",\"M\"]", 20, "output.fields[1]", "\"M\" is listed twice"},
};

TEST(Case, MagnetOverrideErrors) {
  for (const BadSet& b : kBadMagnetOverrides) {
    SCOPED_TRACE(b.set);
    const CaseError e = expect_error([&] { load_case_text(kMagnetBase, "m.toml", {b.set}); });
    EXPECT_EQ(e.file, "--set") << e.what();
    EXPECT_EQ(e.line, 1) << e.what();
    EXPECT_EQ(e.column, b.col) << e.what();
    EXPECT_EQ(e.key, b.key) << e.what();
    EXPECT_NE(e.message.find(b.substring), std::string::npos) << e.what();
  }
}

TEST(Case, MagneticOutputFieldsWithMagnets) {
  const Case c = load_case_text(kMagnetBase, "m.toml",
                                {"output.fields=[\"magnetic_force\", \"M\", \"H\", \"id\"]"});
  EXPECT_EQ(c.output.fields, (std::vector<std::string>{"magnetic_force", "M", "H", "id"}));
  // Without magnets the error names the first magnetic field, in the file.
  const CaseError e = expect_error(
      [&] { load_case_text(kBase + "[output]\nfields = [\"id\", \"M\", \"H\"]\n", "b.toml"); });
  EXPECT_EQ(e.key, "output.fields[1]");
  EXPECT_EQ(e.line, 15);
  EXPECT_EQ(e.column, 17);
  // Removing the magnets through --set makes the file's fields wrong.
  const CaseError r = expect_error([&] {
    load_case_text(kMagnetBase + "[output]\nfields = [\"H\"]\n", "m.toml", {"magnet=[]"});
  });
  EXPECT_EQ(r.key, "output.fields[0]");
  EXPECT_EQ(r.file, "m.toml");
}

// The rule: ez = axis; ex = normalize(world_y x ez), or normalize(ez x world_x) when ez is
// parallel to world y; ey = ez x ex.
TEST(Case, BarLocalAxesRule) {
  using ferro::bar_local_axes;
  auto expect_vec = [](const Vec3d& a, const Vec3d& b) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-15) << k;
  };
  auto ax = bar_local_axes({0, 0, 1});  // the common case: local = world
  expect_vec(ax[0], {1, 0, 0});
  expect_vec(ax[1], {0, 1, 0});
  expect_vec(ax[2], {0, 0, 1});
  ax = bar_local_axes({0, 0, -3});
  expect_vec(ax[0], {-1, 0, 0});
  expect_vec(ax[1], {0, 1, 0});
  expect_vec(ax[2], {0, 0, -1});
  ax = bar_local_axes({2, 0, 0});
  expect_vec(ax[0], {0, 0, -1});
  expect_vec(ax[1], {0, 1, 0});
  ax = bar_local_axes({0, 1, 0});  // parallel to world y: ex = ez x world_x
  expect_vec(ax[0], {0, 0, -1});
  expect_vec(ax[1], {-1, 0, 0});
  ax = bar_local_axes({0, -1, 0});
  expect_vec(ax[0], {0, 0, 1});
  expect_vec(ax[1], {-1, 0, 0});
  // Any axis: a right-handed orthonormal frame with ez along the axis and ex normal to world y.
  for (const Vec3d& a : {Vec3d{1, 1, 0}, Vec3d{0.3, -0.2, 0.9}, Vec3d{-1, 2, 3}, Vec3d{1e-9, 1, 0},
                         Vec3d{1e-300, 0, 1e-300}}) {
    SCOPED_TRACE(vec_text(a));
    ax = bar_local_axes(a);
    auto dot = [](const Vec3d& u, const Vec3d& v) {
      return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    };
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(dot(ax[i], ax[j]), i == j ? 1 : 0, 1e-14);
    const Vec3d c{ax[0][1] * ax[1][2] - ax[0][2] * ax[1][1],
                  ax[0][2] * ax[1][0] - ax[0][0] * ax[1][2],
                  ax[0][0] * ax[1][1] - ax[0][1] * ax[1][0]};
    expect_vec(c, ax[2]);  // ex x ey = ez
    const double n = std::sqrt(dot(a, a));
    if (n > 1e-100) {
      EXPECT_NEAR(dot(ax[2], a) / n, 1, 1e-14);
    }
    EXPECT_NEAR(ax[0][1], 0, 1e-15);  // ex is normal to world y
  }
  // Through the loader: a bar along world x with size [0.4, 0.1, 0.2] reaches 0.2 along world
  // z (its local x is -z), 0.05 along y and 0.1 along x.
  const std::string bar = kEmptyTank + R"(
[[magnet]]
kind = "bar"
position = [0.5, 0.5, 0.5]
size = [0.4, 0.1, 0.2]
magnetization = [1e5, 0, 0]
)";
  auto box = [&](const Vec3d& mn, const Vec3d& mx) {
    return bar + "[[fluid.block]]\nmin = " + vec_text(mn) + "\nmax = " + vec_text(mx) + "\n";
  };
  EXPECT_NO_THROW(load_case_text(box({0, 0, 0.71}, {1, 1, 1}), "x.toml"));
  EXPECT_THROW(load_case_text(box({0, 0, 0.69}, {1, 1, 1}), "x.toml"), CaseError);
  EXPECT_NO_THROW(load_case_text(box({0, 0.56, 0}, {1, 1, 1}), "x.toml"));
  EXPECT_THROW(load_case_text(box({0, 0.54, 0}, {1, 1, 1}), "x.toml"), CaseError);
  EXPECT_NO_THROW(load_case_text(box({0.61, 0, 0}, {1, 1, 1}), "x.toml"));
  EXPECT_THROW(load_case_text(box({0.59, 0, 0}, {1, 1, 1}), "x.toml"), CaseError);
}

// A block just outside a magnet body passes, just inside fails, for every pair of shapes.
TEST(Case, MagnetBodyOverlap) {
  const double a = 1 / std::sqrt(2.0);
  // A bar rotated 45 degrees about z: ez = (a, a, 0), ex = -z, ey = (-a, a, 0); half edges
  // 0.05 (ex), 0.05 (ey), 0.2 (ez); centre (0.5, 0.5, 0.5). Its world bounding box reaches
  // x, y in 0.5 -+ 0.177.
  const std::string bar = kEmptyTank + R"(
[[magnet]]
kind = "bar"
name = "rotated"
position = [0.5, 0.5, 0.5]
size = [0.1, 0.1, 0.4]
magnetization = [1e5, 1e5, 0]
)";
  const std::string dipole = kEmptyTank + R"(
[[magnet]]
kind = "dipole"
position = [0.5, 0.5, 0.5]
moment = [0, 0, 1]
radius = 0.1
)";
  auto box = [](const std::string& base, const Vec3d& mn, const Vec3d& mx) {
    return base + "[[fluid.block]]\nmin = " + vec_text(mn) + "\nmax = " + vec_text(mx) + "\n";
  };
  auto sphere = [](const std::string& base, const Vec3d& c, double r) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", r);
    return base + "[[fluid.block]]\nshape = \"sphere\"\ncenter = " + vec_text(c) +
           "\nradius = " + buf + "\n";
  };
  auto overlaps = [](const std::string& text) {
    try {
      load_case_text(text, "o.toml");
    } catch (const CaseError& e) {
      EXPECT_EQ(e.key, "fluid.block[0]") << e.what();
      EXPECT_NE(e.message.find("overlaps magnet[0]"), std::string::npos) << e.what();
      return true;
    }
    return false;
  };
  for (double f : {1.01, 0.99}) {
    SCOPED_TRACE(f);
    const bool inside = f < 1;
    // Bar vs box: the box {x >= 0.5 + s, y <= 0.5 - s} is at distance sqrt(2) s - 0.05 from the
    // bar's side face (along ey), inside the bar's world bounding box for any s < 0.177.
    const double s = 0.05 / std::sqrt(2.0) * f;
    EXPECT_EQ(overlaps(box(bar, {0.5 + s, 0.1, 0.3}, {0.9, 0.5 - s, 0.7})), inside);
    // Bar vs box beyond its tip (the ez face at 0.2 from the centre).
    // The box's corner is the nearest point; the bar's world bounding box contains it.
    const double t = 0.5 + 0.2 * a * f;
    EXPECT_EQ(overlaps(box(bar, {t, t, 0.3}, {0.95, 0.95, 0.7})), inside);
    // Bar vs box over an edge: box above z = 0.55 (the ex face), over the bar's centre.
    EXPECT_EQ(overlaps(box(bar, {0.4, 0.4, 0.5 + 0.05 * f}, {0.6, 0.6, 0.8})), inside);
    // Bar vs sphere off the corner edge between the ez and ey faces: distance sqrt(2) d.
    const double r = 0.1, d = r / std::sqrt(2.0) * f;
    const Vec3d c{0.5 + (0.2 + d) * a + (0.05 + d) * -a, 0.5 + (0.2 + d) * a + (0.05 + d) * a, 0.5};
    EXPECT_EQ(overlaps(sphere(bar, c, r)), inside);
    // Bar vs box separated only by an edge-edge axis (world x cross the bar's ey): a bar along
    // axis [1, 1, 1] (ex = (1, 0, -1)/sqrt(2), ey = (-1, 2, -1)/sqrt(6)), long along ey, and a
    // box long along x, centres apart along (0, 1, 2)/sqrt(5). The face axes separate them only
    // beyond 0.2646; the axis x cross ey beyond 0.13743.
    {
      const double dist = 0.1374346493887517 * f;
      const Vec3d c{0.5, 0.5 + dist / std::sqrt(5.0), 0.5 + 2 * dist / std::sqrt(5.0)};
      const std::string tilted = kEmptyTank +
                                 "[[magnet]]\nkind = \"bar\"\nposition = " + vec_text(c) +
                                 "\nsize = [0.1, 0.6, 0.1]\nmagnetization = [0, 0, 1e5]\n"
                                 "axis = [1, 1, 1]\n";
      EXPECT_EQ(overlaps(box(tilted, {0.2, 0.45, 0.45}, {0.8, 0.55, 0.55})), inside);
    }
    // Dipole sphere vs box at its corner direction: distance sqrt(3) e.
    const double e = 0.1 / std::sqrt(3.0) * f;
    EXPECT_EQ(overlaps(box(dipole, {0.5 + e, 0.5 + e, 0.5 + e}, {1, 1, 1})), inside);
    // Dipole sphere vs sphere: centres 0.3 apart, radii 0.1 and 0.2 / f.
    EXPECT_EQ(overlaps(sphere(dipole, {0.5 + 0.3 * a, 0.5 + 0.3 * a, 0.5}, 0.2 / f)), inside);
  }
  // The error names both and points at the block.
  const CaseError err = expect_error([&] {
    load_case_text(box(bar, {0.4, 0.4, 0.4}, {0.6, 0.6, 0.6}), "o.toml");
  });
  EXPECT_EQ(err.line, 14);
  EXPECT_EQ(err.column, 1);
  EXPECT_EQ(err.message,
            "overlaps magnet[0] (bar \"rotated\") body; the fluid must start outside every magnet");
  // No body, no overlap: a point dipole and a uniform field inside the fluid are fine.
  const std::string full = kEmptyTank + "[[fluid.block]]\nmin = [0,0,0]\nmax = [1,1,1]\n" + R"(
[[magnet]]
kind = "dipole"
position = [0.5, 0.5, 0.5]
moment = [0, 0, 1]
[[magnet]]
kind = "uniform"
field = [0, 0, 1]
)";
  EXPECT_NO_THROW(load_case_text(full, "f.toml"));
  // Only t = 0 counts: a key at t = 0 moves the body, later keys do not matter.
  const std::string moving = dipole + "[[magnet.key]]\nt = 0\nposition = [0.5, 0.5, 0.05]\n" +
                             "[[fluid.block]]\nmin = [0.3, 0.3, 0.3]\nmax = [0.7, 0.7, 0.7]\n";
  EXPECT_TRUE(overlaps(box(dipole, {0.3, 0.3, 0.3}, {0.7, 0.7, 0.7})));
  EXPECT_FALSE(overlaps(moving));
  EXPECT_FALSE(overlaps(box(dipole + "[[magnet.key]]\nt = 0.5\nposition = [0.5, 0.5, 0.85]\n",
                            {0, 0, 0.7}, {1, 1, 1})));
  EXPECT_TRUE(overlaps(box(dipole + "[[magnet.key]]\nt = 0.5\nposition = [0.5, 0.5, 0.05]\n",
                           {0.3, 0.3, 0.3}, {0.7, 0.7, 0.7})));
  // Through --set: moving the magnet into a block of the file.
  const CaseError s = expect_error([&] {
    load_case_text(box(dipole, {0, 0, 0.7}, {1, 1, 1}), "o.toml",
                   {"magnet[0].position=[0.5,0.5,0.65]"});
  });
  EXPECT_EQ(s.key, "fluid.block[0]");
}

// ---- Particle estimate ----

TEST(Case, EstimateParticlesExact) {
  Case c;
  c.domain.min = {0, 0, 0};
  c.domain.max = {1, 0.5, 0.3};
  c.fluid.spacing = 0.1;
  FluidBlock box;
  box.min = {0, 0, 0};
  box.max = {0.5, 0.5, 0.3};
  c.fluid.blocks.push_back(box);
  auto e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, 5 * 5 * 3);
  EXPECT_EQ(e.boundary, 14 * 9 * 7 - 10 * 5 * 3);
  // Box edges that are not whole multiples: whole cells only, lo + (i + 1/2) s <= hi - s/2
  // (4.6 spacings gave 5 points before issue 16, the last cell over-filling the block).
  c.fluid.blocks[0].max = {0.44, 0.46, 0.3};  // 4.4 -> 4 points; 4.6 -> 4 points
  e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, 4 * 4 * 3);
  FluidBlock sphere;
  sphere.shape = FluidBlock::Shape::Sphere;
  sphere.center = {0.5, 0.25, 0.15};
  sphere.radius = 0.123;
  c.fluid.spacing = 0.01;
  c.fluid.blocks = {sphere};
  e = ferro::estimate_particles(c);
  EXPECT_EQ(e.fluid, brute_force_sphere(sphere, 0.01));
  EXPECT_NEAR(e.fluid, 4.0 / 3.0 * kPi * std::pow(12.3, 3), 0.03 * e.fluid);
  c.fluid.blocks = {sphere, box};  // blocks add up
  c.fluid.blocks[1].max = {0.5, 0.5, 0.3};
  EXPECT_EQ(ferro::estimate_particles(c).fluid, e.fluid + 50 * 50 * 30);
}

// Blocks that meet: touching at an odd position (0.23 m, not a whole number of spacings from
// either block's corner) or a sphere beside a box start at no more than the rest density, so the
// compressed-start check (io/case_start_density.cpp) lets them through; overlapping lattices
// are refused (tests/bad_cases/blocks_overlap_compressed.toml) unless the key allows them.
TEST(Case, StartCompressionRefusesOnlyOverlappingLattices) {
  const std::string head =
      "name = \"b\"\n[domain]\nmin = [0,0,0]\nmax = [1,1,1]\n[fluid]\nspacing = 0.05\n";
  const std::string touching = head +
                               "[[fluid.block]]\nmin = [0,0,0]\nmax = [0.23,0.5,0.5]\n"
                               "[[fluid.block]]\nmin = [0.23,0,0]\nmax = [0.7,0.5,0.5]\n"
                               "[[fluid.block]]\nshape = \"sphere\"\ncenter = [0.5,0.25,0.745]\n"
                               "radius = 0.245\n";
  EXPECT_NO_THROW(load_case_text(touching, "t.toml"));
  int b = 0, other = 0;
  EXPECT_LE(ferro::max_start_density_ratio(load_case_text(touching, "t.toml"), &b, &other),
            1.005);  // a sphere beside a box: its lattice is offset, 0.05% at most
  const std::string overlap = head +
                              "[[fluid.block]]\nmin = [0,0,0]\nmax = [0.5,0.5,0.5]\n"
                              "[[fluid.block]]\nmin = [0.23,0,0]\nmax = [0.7,0.5,0.5]\n";
  EXPECT_THROW(load_case_text(overlap, "o.toml"), CaseError);
  const Case c = load_case_text(overlap + "", "o.toml", {"fluid.max_start_compression=0.5"});
  EXPECT_NEAR(ferro::max_start_density_ratio(c, &b, &other), 1.270, 0.001);
  EXPECT_EQ(b, 1);
  EXPECT_EQ(other, 0);
}

TEST(Case, TooManyParticlesRejected) {
  // 400^3 = 64e6 fluid particles: over the 50 million limit wherever it runs.
  const std::string text =
      "name = \"big\"\n[domain]\nmin = [0,0,0]\nmax = [1,1,1]\n[fluid]\nspacing = 0.0025\n"
      "[[fluid.block]]\nmin = [0,0,0]\nmax = [1,1,1]\n";
  const CaseError e = expect_error([&] { load_case_text(text, "big.toml"); });
  EXPECT_EQ(e.key, "fluid.spacing");
  EXPECT_EQ(e.line, 6);
  EXPECT_EQ(e.column, 11);
  EXPECT_NE(e.message.find("64000000 fluid + 1939264 boundary"), std::string::npos) << e.what();
  EXPECT_NE(e.message.find("limit of 50000000"), std::string::npos) << e.what();
}

TEST(Case, ParticleCountNearLimitDependsOnMemory) {
  // 300^3 = 27e6 fluid + 1094464 boundary: under 50 million, 11.2 GB at 400 B/particle.
  const std::string text =
      "name = \"big\"\n[domain]\nmin = [0,0,0]\nmax = [3,3,3]\n[fluid]\nspacing = 0.01\n"
      "[[fluid.block]]\nmin = [0,0,0]\nmax = [3,3,3]\n";
  const double total = 27e6 + (304.0 * 304 * 304 - 27e6);
  const double mem = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGE_SIZE);
  if (total * 400 <= mem) {
    const Case c = load_case_text(text, "big.toml");
    EXPECT_EQ(ferro::estimate_particles(c).fluid, 27e6);
  } else {
    const CaseError e = expect_error([&] { load_case_text(text, "big.toml"); });
    EXPECT_EQ(e.key, "fluid.spacing");
    EXPECT_NE(e.message.find("but the machine has"), std::string::npos) << e.what();
  }
}

TEST(Case, MemoryLimitRejects) {
  // FERRO_MEMORY_LIMIT caps the memory the check assumes, so this runs on any machine: 1 GiB
  // holds about 2.7 million particles at 400 B; a 150^3 block (3.4 million) is refused, a
  // 100^3 one (1 million) loads.
  const auto text = [](int n) {
    return "name = \"mem\"\n[domain]\nmin = [0,0,0]\nmax = [1,1,1]\n[fluid]\nspacing = " +
           std::to_string(1.0 / n) + "\n[[fluid.block]]\nmin = [0,0,0]\nmax = [1,1,1]\n";
  };
  setenv("FERRO_MEMORY_LIMIT", "1073741824", 1);
  const CaseError e = expect_error([&] { load_case_text(text(150), "mem.toml"); });
  EXPECT_NO_THROW(load_case_text(text(100), "mem.toml"));
  unsetenv("FERRO_MEMORY_LIMIT");
  EXPECT_EQ(e.key, "fluid.spacing");
  EXPECT_NE(e.message.find("but the machine has 1.0 GiB (FERRO_MEMORY_LIMIT)"), std::string::npos)
      << e.what();
}

}  // namespace

// Code points toml++ 3.3.0 cannot classify safely are refused anywhere, with their position;
// others are fine inside strings (found by fuzzing: tests/fuzz/, docs/fuzzing.md).
TEST(Case, CodePointsTheTomlLibraryMisreadsAreRefused) {
  auto utf8 = [](uint32_t c) {
    std::string s;
    if (c < 0x800) {
      s += char(0xC0 | (c >> 6));
    } else {
      s += char(0xE0 | (c >> 12));
      s += char(0x80 | ((c >> 6) & 0x3F));
    }
    s += char(0x80 | (c & 0x3F));
    return s;
  };
  const std::string head =
      "name = \"u\"\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n[fluid]\n"
      "spacing = 0.1\n[output]\ndir = \"runs/";
  for (uint32_t c : {0xE9u, 0x499u, 0x2C60u, 0x3030u, 0xFC00u}) {
    try {
      ferro::load_case_text(head + utf8(c) + "\"\n", "u.toml");
      ADD_FAILURE() << std::hex << c << " was accepted";
    } catch (const ferro::CaseError& e) {
      EXPECT_EQ(e.line, 8);
      EXPECT_EQ(e.column, 13);
      EXPECT_NE(e.message.find("cannot be read"), std::string::npos) << e.what();
    }
  }
  for (uint32_t c : {0x20ACu, 0x4E2Du, 0x3000u}) {  // euro sign, a CJK ideograph, ideographic space
    const ferro::Case k = ferro::load_case_text(head + utf8(c) + "\"\n", "u.toml");
    EXPECT_EQ(k.output.dir, "runs/" + utf8(c));
  }
}
