// The one table of the step's stages (engine/stages/registry.h). Each row: the run.json name,
// the case keys that build it, its source, when it is needed, the function that runs it
// (engine/stages/*.cpp), and whether it also runs once before frame 0. The table's order is
// the step's order for both solvers: a solver's stages are the rows its test accepts.
#include "engine/stages/registry.h"

#include <sstream>
#include <stdexcept>

#include "engine/simulation.h"
#include "engine/stages/stages.h"
#include "io/case.h"

namespace ferro {

namespace {
bool wcsph(const Case& c) { return c.sph.solver == "wcsph"; }
bool dfsph(const Case& c) { return c.sph.solver == "dfsph"; }
bool mag_solver(const SimParams& P, MagSolver s) { return P.magnetics && P.mag.solver == s; }
}  // namespace

const std::vector<SolverEntry>& solver_registry() {
  static const std::vector<SolverEntry> r{
      {"wcsph", "Solver_WCSPH_Becker2007",
       "Becker & Teschner 2007, Weakly compressible SPH for free surface flows"},
      {"dfsph", "Solver_DFSPH_Bender2015",
       "Bender & Koschier 2015/2017, Divergence-free SPH for incompressible and viscous fluids"}};
  return r;
}

// clang-format off
const std::vector<StageEntry>& stage_registry() {
  using C = const Case&;
  using P = const SimParams&;
  static const std::vector<StageEntry> r{
      {"MagnetMotion_Keyframes", "[[magnet.key]] (a magnet with keyframes)",
       "cubic Hermite path, monotone tangents (Fritsch & Butland 1984)",
       [](C, P p) { return p.magnetics && p.magnets_move; }, stage_magnet_motion, false},
      {"DomainExchange_MortonSFC", "mpirun -np N with N > 1",
       "Z-order split over cells two supports wide, rebalanced; migration and ghosts (Warren & "
       "Salmon 1993, hashed oct-tree)",
       [](C, P p) { return p.ranks > 1; }, stage_domain_exchange, true},
      {"NeighborSearch_UniformGrid", "always",
       "uniform grid, particles counting-sorted by cell (Green 2010, CUDA particles)",
       [](C, P) { return true; }, stage_sort, true},
      {"Density_Summation_Tait", "sph.solver = \"wcsph\"",
       "density summation, Tait equation of state (Becker & Teschner 2007)",
       [](C c, P) { return wcsph(c); }, stage_density, true},

      {"DensityAlpha_DFSPH_Bender2015", "sph.solver = \"dfsph\"",
       "density and the factor alpha (Bender & Koschier 2015)",
       [](C c, P) { return dfsph(c); }, stage_dfsph_density_alpha, true},
      {"HaloRefresh_Density", "mpirun -np N with N > 1, fluid.surface_tension > 0",
       "ghosts take their owners' rho and p (the Akinci normals of ghosts read them)",
       [](C, P p) { return p.surface_tension && p.ranks > 1; }, stage_halo_density, true},
      {"DivergenceSolve_DFSPH_Bender2015", "sph.solver = \"dfsph\", sph.divergence_solve = true",
       "divergence-free solve (Bender & Koschier 2015)",
       [](C c, P p) { return dfsph(c) && p.dfsph.divergence_solve; }, stage_dfsph_divergence_solve,
       false},
      {"SeedCount_Rosensweig_Ishikawa2013", "[spikes] method = \"dynamic\"",
       "seed count from the Rosensweig critical magnetization (Ishikawa et al. 2013, Sec. 3.1)",
       [](C, P p) { return p.spikes && !p.seed.fixed; }, stage_seed_count, false},
      {"SeedCount_Fixed_Ishikawa2012", "[spikes] method = \"fixed\"",
       "a fixed seed count on a hexagonal lattice (Ishikawa et al. 2012, the paper's ref. 2)",
       [](C, P p) { return p.spikes && p.seed.fixed; }, stage_seed_count, false},
      {"SeedDensity_Ishikawa2013", "[spikes]",
       "seeds' mass in the fluid density (Ishikawa et al. 2013, Sec. 3.1)",
       [](C, P p) { return p.spikes; }, stage_seed_density, false},
      {"SurfaceNormals_Akinci2013", "fluid.surface_tension > 0",
       "colour-field normals (Akinci, Akinci & Teschner 2013)",
       [](C, P p) { return p.surface_tension; }, stage_normals, false},

      {"Magnetization_ExternalField", "[[magnet]], magnetics.solver = \"none\"",
       "M from the magnets' field alone (Ishikawa et al. 2013, Eq. A4 without the fluid's field)",
       [](C, P p) { return mag_solver(p, MagSolver::None); }, stage_magnetization, true},
      {"Magnetization_DampedJacobi", "[[magnet]], magnetics.solver = \"jacobi\"",
       "Eq. A4 of Ishikawa et al. 2013 by damped Jacobi (Richardson) iteration",
       [](C, P p) { return mag_solver(p, MagSolver::Jacobi); }, stage_magnetization, true},
      {"Magnetization_ConjugateGradient", "[[magnet]], magnetics.solver = \"cg\"",
       "Eq. A4 of Ishikawa et al. 2013 by Jacobi-preconditioned CG (Hestenes & Stiefel 1952)",
       [](C, P p) { return mag_solver(p, MagSolver::CG); }, stage_magnetization, true},
      {"Magnetization_GaussSeidel", "[[magnet]], magnetics.solver = \"gauss-seidel\"",
       "Eq. A4 of Ishikawa et al. 2013 by Gauss-Seidel sweeps (CPU only)",
       [](C, P p) { return mag_solver(p, MagSolver::GaussSeidel); }, stage_magnetization, true},
      {"Forces_WCSPH_Becker2007", "sph.solver = \"wcsph\"",
       "pressure (Becker & Teschner 2007), viscosity (Monaghan 1992), gravity, wall contact",
       [](C c, P) { return wcsph(c); }, stage_forces, false},
      {"NonPressureForces_Gravity_Viscosity_WallContact", "sph.solver = \"dfsph\"",
       "DFSPH's non-pressure accelerations first (Bender & Koschier 2017)",
       [](C c, P) { return dfsph(c); }, stage_nonpressure_forces, false},
      {"SurfaceTension_Akinci2013", "fluid.surface_tension > 0",
       "cohesion and curvature (Akinci, Akinci & Teschner 2013)",
       [](C, P p) { return p.surface_tension; }, stage_surface_tension, false},
      {"AmbientPressure_Monaghan2000",
       "[[magnet]] with magnetics.solver other than \"none\" (fluid.ambient_pressure absent), or fluid.ambient_pressure > 0",
       "the surroundings' pressure on the free surface, artificial stress against pairing "
       "(Monaghan 2000)",
       [](C, P p) { return p.ambient.p > 0; }, stage_ambient_pressure, false},
      {"MagneticForce_Kelvin", "[[magnet]], magnetics.force = \"kelvin\"",
       "Kelvin force mu0 (m.grad) H (Ishikawa et al. 2013, Eq. A5, sign toward the magnet)",
       [](C, P p) { return p.magnetics && !p.traction; }, stage_magnetic_force, false},
      {"MagneticTraction_Rosensweig1985", "[[magnet]], magnetics.force = \"traction\"",
       "the magnetic stress as the free surface's pressure, p_m + mu0 Mn^2/2 (Rosensweig 1985, "
       "Sec. 5.3)",
       [](C, P p) { return p.magnetics && p.traction; }, stage_magnetic_traction, false},
      {"MagnetBodies_Contact", "[[magnet]] with a body (size, radius) reaching the container",
       "the wall-contact penalty along the body's normal (kernels/body_contact.h)",
       [](C, P p) { return p.magnetics && p.body_contact; }, stage_body_contact, false},
      {"SeedForces_LennardJones_Ishikawa2013", "[spikes]",
       "Lennard-Jones repulsion and the pull to the central field line (Ishikawa et al. 2013, "
       "Eq. 1-2)",
       [](C, P p) { return p.spikes; }, stage_seed_forces, false},
      {"TimeStep_CFL", "sph.solver = \"wcsph\"",
       "CFL on c + |v| (Becker & Teschner 2007), force, viscous and capillary bounds",
       [](C c, P) { return wcsph(c); }, stage_timestep, false},
      {"TimeStep_CFL_Velocity", "sph.solver = \"dfsph\"",
       "CFL on |v| alone, the pressure being implicit (Bender & Koschier 2017)",
       [](C c, P) { return dfsph(c); }, stage_timestep_velocity, false},
      {"Integrator_SymplecticEuler", "sph.solver = \"wcsph\"", "symplectic Euler",
       [](C c, P) { return wcsph(c); }, stage_integrate, false},
      {"Integrator_Velocity_SymplecticEuler", "sph.solver = \"dfsph\"",
       "symplectic Euler, velocity half (Bender & Koschier 2017)",
       [](C c, P) { return dfsph(c); }, stage_integrate_velocity, false},
      {"DensitySolve_DFSPH_Bender2015", "sph.solver = \"dfsph\"",
       "constant-density solve (Bender & Koschier 2015)",
       [](C c, P) { return dfsph(c); }, stage_dfsph_density_solve, false},
      {"Integrator_Position_SymplecticEuler", "sph.solver = \"dfsph\"",
       "symplectic Euler, position half (Bender & Koschier 2017)",
       [](C c, P) { return dfsph(c); }, stage_integrate_position, false},
      {"SeedIntegrator_SymplecticEuler", "[spikes]",
       "symplectic Euler for the seeds, weights ramped (Ishikawa et al. 2013, Sec. 3.1)",
       [](C, P p) { return p.spikes; }, stage_seed_integrate, false},
  };
  return r;
}
// clang-format on

std::vector<const StageEntry*> build_step(const Case& c, const SimParams& P) {
  bool known = false;
  for (const SolverEntry& s : solver_registry()) known = known || c.sph.solver == s.name;
  if (!known) throw std::runtime_error("unknown solver " + c.sph.solver);
  std::vector<const StageEntry*> step;
  for (const StageEntry& e : stage_registry())
    if (e.needed(c, P)) step.push_back(&e);
  return step;
}

namespace {
std::string cell(const char* s) {  // a Markdown table cell: | escaped
  std::string out;
  for (const char* p = s; *p; ++p) out += *p == '|' ? std::string("\\|") : std::string(1, *p);
  return out;
}
}  // namespace

std::string stage_registry_markdown() {
  std::ostringstream o;
  o << "| stage | built by | method |\n|---|---|---|\n";
  for (const StageEntry& e : stage_registry())
    o << "| `" << e.name << "` | " << cell(e.built_by) << " | " << cell(e.cites) << " |\n";
  return o.str();
}

}  // namespace ferro
