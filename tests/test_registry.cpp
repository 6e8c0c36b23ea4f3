// The stage registry (engine/stages/registry.cpp): the step each case builds, in order, and the
// page that quotes the table (docs/architecture.md).
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "engine/stages/registry.h"
#include "tests/sim_helpers.h"

namespace ferro {
namespace {

// ranks: the MPI ranks sharing the fluid (engine/distributed.cpp builds its stages above 1).
std::vector<std::string> names(const Case& c, int ranks = 1) {
  const std::vector<Vec3> x = sample_fluid(c).x;
  SimParams P = derive_params(c, &x);
  P.ranks = ranks;
  std::vector<std::string> v;
  for (const StageEntry* e : build_step(c, P)) v.push_back(e->name);
  return v;
}

// A case that needs every optional stage: surface tension, a keyframed bar magnet whose body
// reaches the container, and dynamic spikes.
Case everything(const std::string& solver) {
  Case c = water_case({0, 0, 0}, {0.05, 0.05, 0.03}, 0.0025);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.05, 0.05, 0.006}));
  c.fluid.surface_tension = 0.03;
  c.sph.solver = solver;
  MagnetSpec m;
  m.kind = MagnetSpec::Kind::Bar;
  m.position = {0.025, 0.025, 0.025};
  m.size = {0.01, 0.01, 0.01};
  m.magnetization = {0, 0, 1e5};
  m.keys.push_back(MagnetKey{0.5, Vec3d{0.025, 0.025, 0.02}, {}, {}, {}});
  c.magnets.push_back(m);
  c.spikes.enabled = true;
  return c;
}

}  // namespace

// The order of the step before the registry existed (the two solver factories of 1834fc3),
// for a case with every optional stage: the table keeps it for both solvers. The one stage added
// since, AmbientPressure_Monaghan2000 (issue 15), comes after surface tension.
TEST(Registry, FullStepKeepsEachSolversOrder) {
  const std::vector<std::string> wcsph{"MagnetMotion_Keyframes",
                                       "NeighborSearch_UniformGrid",
                                       "Density_Summation_Tait",
                                       "SeedCount_Rosensweig_Ishikawa2013",
                                       "SeedDensity_Ishikawa2013",
                                       "SurfaceNormals_Akinci2013",
                                       "Magnetization_ConjugateGradient",
                                       "Forces_WCSPH_Becker2007",
                                       "SurfaceTension_Akinci2013",
                                       "AmbientPressure_Monaghan2000",
                                       "MagneticForce_Kelvin",
                                       "MagnetBodies_Contact",
                                       "SeedForces_LennardJones_Ishikawa2013",
                                       "TimeStep_CFL",
                                       "Integrator_SymplecticEuler",
                                       "SeedIntegrator_SymplecticEuler"};
  EXPECT_EQ(names(everything("wcsph")), wcsph);
  const std::vector<std::string> dfsph{"MagnetMotion_Keyframes",
                                       "NeighborSearch_UniformGrid",
                                       "DensityAlpha_DFSPH_Bender2015",
                                       "DivergenceSolve_DFSPH_Bender2015",
                                       "SeedCount_Rosensweig_Ishikawa2013",
                                       "SeedDensity_Ishikawa2013",
                                       "SurfaceNormals_Akinci2013",
                                       "Magnetization_ConjugateGradient",
                                       "NonPressureForces_Gravity_Viscosity_WallContact",
                                       "SurfaceTension_Akinci2013",
                                       "AmbientPressure_Monaghan2000",
                                       "MagneticForce_Kelvin",
                                       "MagnetBodies_Contact",
                                       "SeedForces_LennardJones_Ishikawa2013",
                                       "TimeStep_CFL_Velocity",
                                       "Integrator_Velocity_SymplecticEuler",
                                       "DensitySolve_DFSPH_Bender2015",
                                       "Integrator_Position_SymplecticEuler",
                                       "SeedIntegrator_SymplecticEuler"};
  EXPECT_EQ(names(everything("dfsph")), dfsph);
}

TEST(Registry, PlainFluidBuildsOnlyTheSolver) {
  Case c = water_case({0, 0, 0}, {0.05, 0.05, 0.05}, 0.005);
  c.fluid.blocks.push_back(box_block({0, 0, 0}, {0.02, 0.02, 0.02}));
  EXPECT_EQ(names(c), (std::vector<std::string>{"NeighborSearch_UniformGrid",
                                                "Density_Summation_Tait", "Forces_WCSPH_Becker2007",
                                                "TimeStep_CFL", "Integrator_SymplecticEuler"}));
  c.sph.solver = "no-such-solver";
  EXPECT_THROW(names(c), std::runtime_error);
}

// Every row is built by some case (no dead rows), each name is unique, and each row carries
// what a reader needs: the keys that build it and its source.
TEST(Registry, EveryRowIsReachableAndDescribed) {
  std::set<std::string> seen, unique;
  for (const char* solver : {"wcsph", "dfsph"})
    for (const char* mag : {"none", "jacobi", "cg", "gauss-seidel"})
      for (const char* method : {"dynamic", "fixed"})
        for (const char* force : {"kelvin", "traction"})
          for (int ranks : {1, 2}) {
            Case c = everything(solver);
            c.magnetics.solver = mag;
            c.magnetics.force = force;
            c.spikes.method = method;
            for (const std::string& n : names(c, ranks)) seen.insert(n);
          }
  for (const StageEntry& e : stage_registry()) {
    EXPECT_TRUE(unique.insert(e.name).second) << "duplicate " << e.name;
    EXPECT_TRUE(seen.count(e.name)) << e.name << " is built by no case";
    EXPECT_GT(std::string(e.built_by).size(), 0u) << e.name;
    EXPECT_GT(std::string(e.cites).size(), 0u) << e.name;
    EXPECT_NE(e.run, nullptr) << e.name;
  }
  EXPECT_EQ(solver_registry().size(), 2u);
}

// docs/architecture.md quotes `ferro stages` between its markers: the page cannot drift from
// the table.
TEST(Registry, ArchitecturePageQuotesTheTable) {
  std::ifstream f(FERRO_SOURCE_DIR "/docs/architecture.md");
  ASSERT_TRUE(f) << "docs/architecture.md";
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string doc = ss.str();
  const std::string begin = "<!-- stage registry: begin (ferro stages) -->\n";
  const std::string end = "<!-- stage registry: end -->";
  const size_t a = doc.find(begin), b = doc.find(end);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(doc.substr(a + begin.size(), b - a - begin.size()), stage_registry_markdown())
      << "regenerate the table with: build/ferro stages";
}

}  // namespace ferro
