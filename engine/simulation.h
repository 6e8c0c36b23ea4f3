// The simulation: particle state plus the step, built from the stages the case needs.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/magnetics.h"
#include "engine/scene.h"
#include "engine/stages/seeds.h"
#include "engine/state.h"
#include "engine/surface.h"
#include "io/case.h"
#include "io/checkpoint.h"
#include "io/point_data.h"
#include "kernels/dfsph.h"
#include "kernels/eos_tait.h"
#include "kernels/exec.h"
#include "kernels/fieldline.h"
#include "kernels/sph_kernel.h"
#include "kernels/surface_tension.h"
#include "kernels/viscosity.h"
#include "kernels/wall_contact.h"

namespace ferro {

// Every number the kernels read, derived once from the case (SI units).
struct SimParams {
  float spacing = 0;  // m
  float mass = 0;     // kg per fluid particle
  float rho0 = 1000;  // kg/m^3
  SphKernel kernel;
  TaitParams tait;
  float c = 0;  // speed of sound, m/s
  ViscosityParams visc;
  WallContactParams contact;
  float nu_physical = 0;  // m^2/s
  bool surface_tension = false;
  SurfaceTensionParams st;
  float sigma = 0;  // N/m
  Vec3 gravity{0, 0, -9.81f};
  float cfl = 0.4f;
  float dt_max = 1e-3f;
  Vec3 domain_min{0, 0, 0}, domain_max{1, 1, 1};
  float max_speed = 0;           // m/s: a faster particle is a blow-up ([solver] max_speed c)
  float max_compression = 0.5f;  // rho/rho0 - 1 above this is a blow-up
  DfsphParams dfsph;             // [sph] solver = "dfsph" only
  // Magnetics: only when the case has [[magnet]]s.
  bool magnetics = false;
  MagneticsParams mag;
  bool magnets_move = false;  // keyframes: the MagnetMotion stage is built
  bool body_contact = false;  // a magnet body reaches into the container
  // Spikes: only when the case has [spikes] (engine/stages/seeds.h, engine/stages/spikes.h).
  bool spikes = false;
  SeedParams seed;
  float spike_beta = 0;              // m^2/A, C0 = beta |H|
  float spike_refine = 16;           // edges per spike wavelength near a spike
  float spike_aspect = 0.8f;         // tip height cap / spacing
  float seed_update_interval = 0;    // s
  int seed_max = 0, seed_count = 0;  // cap; method "fixed": count (0 = the rule at t = 0)
};

// fluid_x: the case's initial fluid positions if already sampled (magnet cases need them).
SimParams derive_params(const Case& c, const std::vector<Vec3>* fluid_x = nullptr);
// Estimate (Pa) of the magnetic pressure the Kelvin force builds in the fluid: mu0 times the
// magnetization integrated up to the strongest external field at the fluid's initial positions
// along the magnets' paths (fluid drawn closer to a magnet can see more; the blow-up guard
// catches a speed of sound that proves too low).
double magnetic_pressure_bound(const Case& c, const std::vector<Vec3>& fluid_x);
// gamma (m^4 kg^-1 s^-2) of Akinci's model for a physical sigma (N/m); see surface_tension.h.
float surface_tension_gamma(float sigma, float rho0, float H);
// Bulk internal pressure (Pa) the cohesion term creates (virial of the pair force).
float cohesion_internal_pressure(float gamma, float rho0, float H);

class Simulation;

// One stage of the step. A stage exists only if the case needs it.
class Stage {
 public:
  virtual ~Stage() = default;
  virtual const char* name() const = 0;
  virtual void run(Simulation& sim) = 0;
};

struct StageTiming {
  std::string name;
  double seconds = 0;
  long long calls = 0;
};

class Simulation {
 public:
  Simulation(const Case& c, Backend backend);
  ~Simulation();

  // Advances one adaptive step, never past t_limit (so frames land on exact times).
  void step(double t_limit);

  double time() const { return t_; }
  long long steps() const { return steps_; }
  double last_dt() const { return dt_; }
  int fluid_count() const { return fluid_.n; }
  int boundary_count() const { return boundary_.n; }
  const SimParams& params() const { return params_; }
  const Exec& exec() const { return exec_; }
  Backend backend() const { return exec_.backend; }
  const std::vector<StageTiming>& timings() const { return timing_; }
  std::vector<std::string> stage_names() const;

  // Host copies in creation order (by particle id), for output and tests.
  std::vector<Vec3> positions() const;
  std::vector<Vec3> velocities() const;
  std::vector<float> densities() const;
  std::vector<float> pressures() const;
  PointCloud fluid_cloud(const std::vector<std::string>& fields) const;
  PointCloud boundary_cloud() const;
  double kinetic_energy() const;  // J
  // Device bytes held by this simulation (buffers in the backend's space).
  size_t device_bytes() const;

  // State access for stages.
  FluidState& fluid() { return fluid_; }
  BoundaryState& boundary() { return boundary_; }
  double dt() const { return dt_; }
  void set_dt(double dt) { dt_ = dt; }
  double dt_limit() const { return dt_limit_; }  // viscous, capillary and dt_max bounds
  double t_limit() const { return t_limit_; }    // the step must not pass this time
  MagneticsState* magnetics() { return mag_.get(); }
  // The fluid as smoothed dipoles for field evaluation away from the particles (field lines,
  // field grids); empty unless the solver is mutual (not "none").
  FluidDipoles fluid_dipoles() const;
  // The free surface of the fluid now (engine/surface.h): cube in m, iso of the colour field;
  // mode and smoothing from the case's [surface].
  PointCloud surface_cloud(float cube, float iso) const;
  SurfaceMesh surface_mesh(float cube, float iso) const;
  // Everything the next step reads (particles in their current order, magnetization, time,
  // counters), and its inverse on a Simulation built from the same case. On the CPU a restored
  // run continues bit for bit.
  CheckpointData checkpoint() const;
  void restore(const CheckpointData& d);
  // Factor on every time step (the retry after an instability halves it).
  double dt_scale() const { return dt_scale_; }
  void set_dt_scale(double s) { dt_scale_ = s; }
  // Moves the boundary particles of moving magnet bodies to time t and re-sorts the boundary.
  void move_bodies(double t);
  bool bodies_move() const { return bodies_move_; }
  const MagneticsState* magnetics() const { return mag_.get(); }
  SeedState* seeds() { return seeds_.get(); }
  const SeedState* seeds() const { return seeds_.get(); }
  // DFSPH's kappa and solve statistics; null unless [sph] solver = "dfsph".
  DfsphState* dfsph() { return dfsph_.get(); }
  const DfsphState* dfsph() const { return dfsph_.get(); }

 private:
  void init_particles(const Case& c, const FluidSample& fs);
  template <class T>
  std::vector<T> by_id(const Buffer<T>& b) const;

  Exec exec_;
  SimParams params_;
  SurfaceOptions surface_;  // [surface] mode and smoothing (cube and iso come per call)
  FluidState fluid_;
  BoundaryState boundary_;
  std::unique_ptr<MagneticsState> mag_;
  std::unique_ptr<SeedState> seeds_;
  std::unique_ptr<DfsphState> dfsph_;
  // Boundary samples on the host (walls first, then magnet bodies), to rebuild moving bodies.
  std::vector<Vec3> boundary_host_x_;
  std::vector<float> boundary_host_psi_;
  std::vector<int> body_owner_;  // magnet index of each body sample
  std::vector<Vec3> body_offset_;
  std::vector<float> body_volume_;
  int n_wall_ = 0;
  bool bodies_move_ = false;
  int bodies_active_ = 0;  // body samples inside the container at the last boundary sort
  bool sorted_once_ = false;
  void sort_boundary();
  bool inside_domain(Vec3 x) const;
  // Psi_b per volume of a boundary sample (kg/m^3): the fluid's mass calibration.
  double boundary_mass_per_volume() const {
    return params_.mass / (double(params_.spacing) * params_.spacing * params_.spacing);
  }
  std::vector<std::unique_ptr<Stage>> stages_;
  std::vector<StageTiming> timing_;
  double t_ = 0, dt_ = 0, dt_limit_ = 0, t_limit_ = 0, dt_scale_ = 1;
  long long steps_ = 0;
};

// Solver registry: [sph] solver = NAME -> the list of stages of one step.
using SolverFactory = std::vector<std::unique_ptr<Stage>> (*)(const SimParams&);
const std::map<std::string, SolverFactory>& solver_registry();
// A stage that calls fn, named n in run.json (engine/stages/sph_wcsph.cpp).
std::unique_ptr<Stage> make_fn_stage(const char* n, void (*fn)(Simulation&));

// Bender & Koschier 2015/2017, divergence-free SPH ([sph] solver = "dfsph"): engine/stages/sph_dfsph.cpp.
struct Solver_DFSPH_Bender2015 {
  static std::vector<std::unique_ptr<Stage>> stages(const SimParams& P);
};

// Magnetics stages (engine/stages/magnetics_stages.cpp), built only for cases with magnets.
void stage_sort(Simulation& sim);     // engine/stages/sph_wcsph.cpp
void stage_density(Simulation& sim);  // engine/stages/sph_wcsph.cpp
// Stages both solvers build (engine/stages/sph_wcsph.cpp): akinci normals, surface tension; gravity,
// wall contact and viscosity without pressure (DFSPH's non-pressure accelerations); the CFL
// step on velocity alone (DFSPH: no speed-of-sound term), with the same blow-up guard.
void stage_normals(Simulation& sim);
void stage_surface_tension(Simulation& sim);
void stage_nonpressure_forces(Simulation& sim);
void stage_timestep_velocity(Simulation& sim);
// DFSPH stages (engine/stages/sph_dfsph.cpp), public for the tests: density and alpha; the divergence
// solve (corrects v, records its iterations in sim.dfsph()).
void stage_dfsph_density_alpha(Simulation& sim);
void stage_dfsph_divergence_solve(Simulation& sim);
// out[i] = a[i] + the pressure acceleration of DFSPH's stored kappa (for the seeds).
void dfsph_acceleration_with_pressure(Simulation& sim, Vec3* out);
// Largest |v| and |a| of n particles (+inf if any is not finite); sv, sa: n floats of scratch
// that then hold each particle's |v| and |a|. engine/stages/sph_wcsph.cpp.
void max_speed_and_accel(const Exec& ex, const Vec3* v, const Vec3* a, int n, float* sv, float* sa,
                         double& vmax, double& amax);
void stage_magnet_motion(Simulation& sim);
void stage_magnetization(Simulation& sim);
void stage_magnetic_force(Simulation& sim);
void stage_body_contact(Simulation& sim);

}  // namespace ferro
