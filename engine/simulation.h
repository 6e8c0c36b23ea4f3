// The simulation: particle state plus the step, built from the stages the case needs.
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/dipole_let.h"
#include "engine/domain.h"
#include "engine/magnetics.h"
#include "engine/scene.h"
#include "engine/spike_pattern.h"
#include "engine/state.h"
#include "engine/surface.h"
#include "io/case.h"
#include "io/checkpoint.h"
#include "io/point_data.h"
#include "kernels/ambient_pressure.h"
#include "kernels/dfsph.h"
#include "kernels/eos_tait.h"
#include "kernels/exec.h"
#include "kernels/fieldline.h"
#include "kernels/magnetic_traction.h"
#include "kernels/seed_forces.h"
#include "kernels/seed_lj.h"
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
  // Ambient pressure on the free surface (kernels/ambient_pressure.h); stage built when p > 0.
  AmbientPressureParams ambient;
  float ambient_sigma = 0;  // N/m: the surface tension the ambient stage adds (an estimate)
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
  // [magnetics] force = "traction": the magnetic stress as a surface pressure
  // (kernels/magnetic_traction.h) instead of the Kelvin body force.
  bool traction = false;
  MagneticTractionParams traction_params;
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
  int ranks = 1;                     // MPI ranks sharing the fluid (engine/distributed.cpp)
};

// fluid_x: the case's initial fluid positions if already sampled (magnet cases need them).
SimParams derive_params(const Case& c, const std::vector<Vec3>* fluid_x = nullptr);
// The linear Rosensweig theory for the case's fluid and gravity (kernels/seed_lj.h), and the tip
// finder at its scale over the container (engine/spike_pattern.h): the physical mode's frames,
// the seeds' spacing and `ferro bench accuracy`'s spike metrics share them.
Rosensweig case_rosensweig(const Case& c);
SpikeFinder case_spike_finder(const Case& c);
// Estimate (Pa) of the magnetic pressure the Kelvin force builds in the fluid: mu0 times the
// magnetization integrated up to the strongest external field at the fluid's initial positions
// along the magnets' paths (fluid drawn closer to a magnet can see more; the blow-up guard
// catches a speed of sound that proves too low).
// traction (optional): the largest magnetic pull on a free surface, mu0 Mn^2/2 + mu0 int M dh,
// with the field inside at most the strongest external field (Pa).
double magnetic_pressure_bound(const Case& c, const std::vector<Vec3>& fluid_x,
                               double* traction = nullptr);
// gamma (m^4 kg^-1 s^-2) of Akinci's model for a physical sigma (N/m); see surface_tension.h.
// support_spacings: the kernel's support in spacings (surface_tension_support_factor).
float surface_tension_gamma(float sigma, float rho0, float H, KernelType kernel,
                            double support_spacings);
// The calibration's correction at supports other than 2 spacings (1 at 2): a calibration on the
// n = 2 period of 8-spacing drops (docs/physics.md, "Surface tension"), linear in between.
double surface_tension_support_factor(KernelType kernel, double support_spacings);
// The surface tension (N/m) that the ambient-pressure stage adds by itself: its pair terms are
// an attraction whose energy falls with the SPH surface, so the free surface is tense with
// sigma_a = k p_a s. k measured by the n = 2 oscillation of drops with no surface tension
// (scripts/ambient_surface_energy.sh, docs/physics.md): 0.53 for the cubic kernel at support 2,
// 0.19 at support 3, linear between and held beyond (Wendland 3: 0.13 or less).
double ambient_surface_tension_estimate(double p_a, double spacing, double support_spacings);
// Bulk internal pressure (Pa) the cohesion term creates (virial of the pair force).
float cohesion_internal_pressure(float gamma, float rho0, float H);

struct StageEntry;  // engine/stages/registry.h

struct StageTiming {
  std::string name;
  double seconds = 0;
  long long calls = 0;
};

class Simulation {
 public:
  // comm: the ranks that share the fluid (engine/domain.h); Comm::self() keeps it on this one.
  Simulation(const Case& c, Backend backend, const Comm& comm = Comm::world());
  ~Simulation();

  // Advances one adaptive step, never past t_limit (so frames land on exact times).
  void step(double t_limit);

  double time() const { return t_; }
  long long steps() const { return steps_; }
  double last_dt() const { return dt_; }
  int fluid_count() const { return int(n_global_); }  // on every rank together
  int boundary_count() const { return boundary_.n; }
  const SimParams& params() const { return params_; }
  const Exec& exec() const { return exec_; }
  Backend backend() const { return exec_.backend; }
  const std::vector<StageTiming>& timings() const { return timing_; }
  std::vector<std::string> stage_names() const;

  // Host copies in creation order (by particle id) of the whole fluid (gathered from every
  // rank: a collective), for output and tests.
  std::vector<Vec3> positions() const;
  std::vector<Vec3> velocities() const;
  std::vector<float> densities() const;
  std::vector<float> pressures() const;
  PointCloud fluid_cloud(const std::vector<std::string>& fields) const;
  // This rank's owned particles only (the whole fluid on one rank): a frame's piece, with the
  // particles' ids in `id`. Not a collective.
  PointCloud fluid_piece(const std::vector<std::string>& fields) const;
  PointCloud boundary_cloud() const;
  double kinetic_energy() const;  // J
  // Device bytes held by this simulation (buffers in the backend's space).
  size_t device_bytes() const;

  // Across ranks (engine/distributed.cpp; all of it collective). The local fluid is the owned
  // particles and their ghosts; owned_mask: 1 owned, 0 ghost per local slot (null on one rank).
  const Comm& comm() const { return *comm_; }
  bool distributed() const { return comm_->distributed(); }
  const float* owned_mask() const { return distributed() ? owned_.data() : nullptr; }
  // The owned mask on the host (empty on one rank, where every particle is owned).
  std::vector<float> owned_host() const {
    return distributed() ? owned_.to_host() : std::vector<float>{};
  }
  int owned_count() const { return n_owned_; }
  void exchange_particles();           // the DomainExchange stage: migrate, rebalance, send ghosts
  void remap_halo();                   // after the neighbour sort (stage_sort)
  void sync_ghosts(Buffer<float>& b);  // ghosts take their owners' values
  void sync_ghosts(Buffer<Vec3>& b);
  // Every rank's device (device_name), in rank order (gathered at construction).
  const std::vector<std::string>& rank_devices() const { return rank_devices_; }
  // The rank owning the cell at x (0 on one rank).
  int owner_of(Vec3 x) const { return distributed() ? part_.owner(x) : 0; }
  // The largest value over the ranks and the particle id that came with it.
  std::pair<double, int> global_worst(double value, int id) const;
  // What the split did over the run (run.json "ranks").
  long long exchanges() const { return exchanges_; }
  long long rebalances() const { return rebalances_; }
  long long migrated() const { return migrated_; }
  double mean_ghosts() const { return exchanges_ ? double(ghosts_sum_) / exchanges_ : 0; }
  // The locally essential trees of field_method "tree" across ranks (null otherwise).
  const DipoleField_LocallyEssentialTree* let() const { return let_.get(); }
  // A rank's particles on the host, as they travel: ids and the carried arrays (x, v, then
  // what follows a particle between steps: m and H, DFSPH's kappa and kappa_v).
  struct Carried {
    std::vector<int32_t> id;
    std::vector<std::vector<Vec3>> vec;
    std::vector<std::vector<float>> sca;
  };
  // Float scratch of the local fluid's size (masked reductions).
  Buffer<float>& scratch3() { return scratch3_; }
  // The whole fluid sorted on rank 0 (empty elsewhere): x, rho, v and, with magnets, H, for
  // the surface and what is interpolated onto it. Gathered (a collective) at the first call of
  // a step, then reused within the step: call it on every rank, first.
  struct WholeFluid {
    int n = 0;
    Buffer<Vec3> x, v, H, m;
    Buffer<float> rho;
    SortedGrid grid;
    long long step = -1;
    double t = -1;
    GridView view() const { return grid.view(x.data()); }
  };
  const WholeFluid& whole_fluid() const;

  // State access for stages.
  FluidState& fluid() { return fluid_; }
  BoundaryState& boundary() { return boundary_; }
  double dt() const { return dt_; }
  void set_dt(double dt) { dt_ = dt; }
  double dt_limit() const { return dt_limit_; }  // viscous, capillary and dt_max bounds
  // What sets the time step: the bound each step took (run.json "time_step"). The first three
  // are fixed for a run (folded into dt_limit); the others come from the state each step.
  enum DtBound { kDtMax, kViscous, kCapillary, kSeeds, kCfl, kAcceleration, kDtBounds };
  static const char* dt_bound_name(int b);
  DtBound dt_limit_bound() const { return dt_limit_bound_; }
  double fixed_dt_bound(int b) const { return fixed_bound_[b]; }  // s; inf where none applies
  void count_dt_bound(DtBound b) { ++bound_steps_[b]; }
  long long dt_bound_steps(int b) const { return bound_steps_[b]; }
  double t_limit() const { return t_limit_; }  // the step must not pass this time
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
  // Across ranks, this rank's part of it without gathering: its owned particles (with their
  // ids) and everything else as checkpoint() has it; scalars pieces, piece, piece_n. Restore
  // takes pieces too (collective: each rank the pieces it holds, merge_checkpoint_pieces).
  CheckpointData checkpoint_piece() const;
  void restore(const CheckpointData& d);
  // Factor on every time step (the retry after an instability halves it).
  double dt_scale() const { return dt_scale_; }
  void set_dt_scale(double s) { dt_scale_ = s; }
  // Moves the boundary particles of moving magnet bodies to time t and re-sorts the boundary.
  void move_bodies(double t);
  bool bodies_move() const { return bodies_move_; }
  const MagneticsState* magnetics() const { return mag_.get(); }
  // The class that computes the dipoles' far field (run.json): across ranks with the tree,
  // DipoleField_LocallyEssentialTree; otherwise the solver's field method.
  std::string field_method_name() const;
  SeedState* seeds() { return seeds_.get(); }
  const SeedState* seeds() const { return seeds_.get(); }
  // [spikes] method = "physical" (issue 17): the tips found on the fluid at each recorded
  // frame (engine/spike_pattern.h); record_spike_pattern finds them now and appends a frame.
  struct PatternFrame {
    double t = 0;
    double wall = -1;   // s: the run's wall time at this frame (-1: not given)
    double relief = 0;  // m: surface_relief over the interior (one lambda_c from the walls)
    std::vector<SpikeTip> tips;
    PatternStats stats;  // of the tips, over the same interior (computed once per frame)
  };
  bool spike_pattern() const { return pattern_on_; }
  const SpikeFinder& pattern_finder() const { return pattern_finder_; }
  double pattern_margin() const { return pattern_margin_; }
  const std::vector<PatternFrame>& pattern_frames() const { return pattern_frames_; }
  void record_spike_pattern(double wall_s = -1);
  // DFSPH's kappa and solve statistics; null unless [sph] solver = "dfsph".
  DfsphState* dfsph() { return dfsph_.get(); }
  const DfsphState* dfsph() const { return dfsph_.get(); }

 private:
  void init_particles(const Case& c, const FluidSample& fs);
  template <class T>
  std::vector<T> by_id(const Buffer<T>& b) const;
  template <class T>
  std::vector<T> gathered_by_id(const Buffer<T>& b) const;
  template <class T>
  std::vector<T> owned_values(const Buffer<T>& b) const;
  template <class T>
  std::vector<T> owned_values(const T* v, size_t n) const;  // n local values, backend memory
  PointCloud fluid_points(const std::vector<std::string>& fields, bool piece) const;
  template <class T>
  void sync_ghosts_impl(T* data);  // fluid_.n values in the backend's memory
  void far_dipoles(const Vec3* x, const Vec3* m, int n, Vec3* out, bool force);
  void split_magnetics();  // the magnetization solve's hooks across ranks
  // field_method "tree" across ranks: far_dipoles through locally essential trees of the
  // owned particles (let_x_: their positions, in the order of let_idx_, their local indices).
  void far_tree(const Vec3* x, const Vec3* m, int n, Vec3* out, bool force);
  std::unique_ptr<DipoleField_LocallyEssentialTree> let_;
  std::vector<int> let_idx_;
  Buffer<Vec3> let_x_, let_m_, let_out_;
  std::string split_field_method_ = "all_pairs";  // the case's method for the whole fluid
  Buffer<Vec3> far_x_, far_m_;                    // every rank's dipoles (far_dipoles)
  const Vec3* far_x_of_ = nullptr;  // the local positions far_x_ was gathered from (null: stale)
  // The first setting this build cannot yet split across ranks ("" if none).
  std::string distributed_unsupported(const Case& c) const;
  void init_split();
  std::vector<Buffer<Vec3>*> carried();  // the arrays that travel with a particle
  bool held_mutual() const {             // held solves keep a mutual part that travels too
    return mag_ && params_.mag.update_every > 1 && params_.mag.solver != MagSolver::None;
  }
  std::vector<Buffer<float>*> carried_scalars();  // and its scalars
  Carried carried_host();                         // all of them, on the host
  void keep_own(Carried all);
  void send_to_owners(Carried given);    // restore from pieces: each particle to its owner
  void take_owned(const Carried& mine);  // keep_own's and send_to_owners' end: the owned set
  CheckpointData checkpoint_impl(bool piece) const;
  void set_local(const Carried& p, int owned);
  SurfaceMesh distributed_surface_mesh(float cube, float iso) const;
  mutable WholeFluid whole_;

  const Comm* comm_ = nullptr;
  SfcPartition part_;
  int n_owned_ = 0;
  long long n_global_ = 0;
  Buffer<float> owned_, scratch3_;
  std::vector<std::vector<int>> send_old_, send_slot_, recv_slot_;
  std::vector<int> recv_first_;
  long long exchanges_ = 0, rebalances_ = 0, migrated_ = 0, ghosts_sum_ = 0;
  long long balanced_fullest_ = 0;
  std::vector<std::string> rank_devices_;  // the fullest rank's particles after the last balance

  Exec exec_;
  SimParams params_;
  SurfaceOptions surface_;  // [surface] mode and smoothing (cube and iso come per call)
  FluidState fluid_;
  BoundaryState boundary_;
  std::unique_ptr<MagneticsState> mag_;
  std::unique_ptr<SeedState> seeds_;
  std::unique_ptr<DfsphState> dfsph_;
  bool pattern_on_ = false;
  SpikeFinder pattern_finder_;
  double pattern_margin_ = 0;  // m: interior = this far from the walls (issue 17: lambda_c)
  std::vector<PatternFrame> pattern_frames_;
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
  std::vector<const StageEntry*> stages_;  // the step, from build_step (registry.h)
  std::vector<StageTiming> timing_;
  double t_ = 0, dt_ = 0, dt_limit_ = 0, t_limit_ = 0, dt_scale_ = 1;
  long long steps_ = 0;
  DtBound dt_limit_bound_ = kDtMax;
  double fixed_bound_[3] = {0, 0, 0};
  long long bound_steps_[kDtBounds] = {};
};

// Pieces of one checkpoint (Simulation::checkpoint_piece) as one piece: the particle arrays
// concatenated, everything else from the first. Throws CheckpointError if they do not fit.
CheckpointData merge_checkpoint_pieces(std::vector<CheckpointData> parts);
// A piece with no particles: what a rank that reads none of a checkpoint's pieces restores.
CheckpointData checkpoint_without_particles(CheckpointData d);

}  // namespace ferro
