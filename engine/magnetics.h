// Induced magnetization (paper Eq. A4) and the magnetic force (Eq. A5) of the fluid
// particles, on either backend. Physics: kernels/dipole_interaction.h.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/magnets.h"
#include "kernels/buffer.h"
#include "kernels/dipole_interaction.h"
#include "kernels/exec.h"
#include "kernels/grid.h"
#include "kernels/magnetization.h"

namespace ferro {

enum class MagSolver { None, Jacobi, CG, GaussSeidel };
MagSolver mag_solver_from_name(const std::string& s);

struct MagneticsParams {
  MagnetizationLaw law;
  MagSolver solver = MagSolver::CG;
  float tolerance = 1e-4f;  // relative residual |H_ext - A m| / |H_ext|
  int max_iterations = 200;
  int update_every = 1;
  float volume = 0;    // m^3, magnetized volume of one particle (m / rho0)
  float theta = 0.3f;  // opening angle of field_method "tree"
  DipoleKernel kernel;
};

struct SolveResult {
  int iterations = 0;   // applications of the interaction matrix
  double residual = 0;  // final relative residual (recomputed, not the recursive one)
  bool converged = true;
  // Langevin law: the last Picard step's change of the secant susceptibility (relative to
  // chi V); the solve is unconverged when this stays above the tolerance after 30 steps even
  // though every linear solve met it. 0 for the linear law.
  double chi_change = 0;
};

// The O(N^2) part behind one interface, so a tree or multipole method can replace it
// (issue 6): point-dipole field and force sums over all other particles.
class DipoleTree;

class DipoleFieldMethod {
 public:
  virtual ~DipoleFieldMethod() = default;
  virtual const char* name() const = 0;
  // The positions of the following field and force calls (a tree builds here); call again
  // after they move. A method may also rebuild when x or n differ from the last call.
  virtual void prepare(const Exec& ex, const Vec3* x, int n) { (void)ex, (void)x, (void)n; }
  // H_far[i] = sum_{j != i} point-dipole field of m[j] at x[i] (A/m).
  virtual void field(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* H_far) = 0;
  // F[i] = sum_{j != i} force of point dipole m[j] on point dipole m[i] (N).
  virtual void force(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* F) = 0;
};

// Direct summation, tiled on the GPU (Nyland, Harris & Prins 2007, GPU Gems 3 ch. 31):
// [magnetics] field_method = "all_pairs".
class DipoleField_AllPairs final : public DipoleFieldMethod {
 public:
  const char* name() const override { return "DipoleField_AllPairs"; }
  void field(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* H_far) override;
  void force(const Exec& ex, const Vec3* x, const Vec3* m, int n, Vec3* F) override;
};

// Direct sums at nt targets xt (with moments mt for the force) from ns sources (xs, ms), the
// target's own coincident copy among them adding nothing: the far field across MPI ranks.
void mag_field_from(const Exec& ex, const Vec3* xt, int nt, const Vec3* xs, const Vec3* ms, int ns,
                    Vec3* out);
void mag_force_from(const Exec& ex, const Vec3* xt, const Vec3* mt, int nt, const Vec3* xs,
                    const Vec3* ms, int ns, Vec3* out);

// name: "all_pairs" or "tree" (theta: the tree's opening angle).
std::unique_ptr<DipoleFieldMethod> make_field_method(const std::string& name, float theta = 0.3f);
// field_method = "auto": the tree from this many fluid particles, all-pairs below, where the
// tree's build and many small passes cost more than the n^2 sum (docs/benchmarks.md). CPU, 2
// cores: the tree is 1.1x faster at 1,024 (field + build). H100 (staged sweeps): a sweep costs
// the same at 23k (0.49 ms), the tree 0.61 against 0.8 ms at 29k and 0.62 against 1.2 at 35k,
// with a 0.7-0.9 ms build a solve.
constexpr int kTreeCrossoverCpu = 1000;
constexpr int kTreeCrossoverCuda = 30000;
// The method "auto" stands for at n fluid particles on backend b (other names unchanged).
std::string resolve_field_method(const std::string& name, int n, Backend b);

// Solves (1/(chi V) - K) m = H_ext for the particles' moments m (A m^2), K the smoothed
// dipole interaction (SPD system, see dipole_interaction.h), warm-started from m.
// Positions must be sorted by the grid (neighbours within the kernel support).
class MagnetizationSolver {
 public:
  MagnetizationSolver(const MagneticsParams& P, const std::string& field_method);
  // Across MPI ranks (engine/distributed.cpp): the n particles are a rank's owned ones and its
  // ghosts. Sums run over the owned ones (mask) and every rank's (sum); the far field and
  // force come from every rank's dipoles (far: out = field, or force when `force`, at the n
  // local particles); after K m the ghosts take their owners' values (sync), so every vector
  // of the solve agrees between a particle and its ghosts.
  struct Split {
    std::function<const float*()> mask;
    std::function<double(double)> sum, max;
    std::function<void(Vec3*)> sync;
    std::function<void(const Vec3* x, const Vec3* m, int n, Vec3* out, bool force)> far;
  };
  void set_split(Split s) { split_ = std::move(s); }
  const MagneticsParams& params() const { return P_; }
  // m: in/out moments (warm start); H: out, total field at each particle (A/m).
  SolveResult solve(const Exec& ex, const Vec3* x, const GridView& g, int n, const MagnetSet& mags,
                    Vec3* m, Vec3* H);
  // F: out, magnetic force (N) on each particle: mu0 (m . grad) H_ext plus, unless the solver
  // is "none", the smoothed dipole forces of all other particles. solved_here: x has not
  // moved since the last solve() (the step's force after its solve), so the field method keeps
  // what it prepared for that solve (the tree) instead of building it again.
  void force(const Exec& ex, const Vec3* x, const GridView& g, int n, const MagnetSet& mags,
             const Vec3* m, Vec3* F, bool solved_here = false);
  // F: out, mu0 (m . grad) H_ext alone (the magnets' part of force()).
  void external_force(const Exec& ex, int n, const MagnetSet& mags, const Vec3* x, const Vec3* m,
                      Vec3* F);
  // |H_ext| over the particles (A/m, the 2-norm of the n field vectors); solve() records it for
  // its own positions (last_external_norm).
  double external_norm(const Exec& ex, const MagnetSet& mags, const Vec3* x, int n);
  double last_external_norm() const { return hnorm_; }
  // out = K m: the field of all particles' smoothed dipoles at each particle, self included.
  void apply_K(const Exec& ex, const Vec3* x, const GridView& g, int n, const Vec3* m, Vec3* out);
  const DipoleFieldMethod& field_method() const { return *field_; }

 private:
  void ensure(Backend b, int n);
  SolveResult linear_solve(const Exec& ex, const Vec3* x, const GridView& g, int n, Vec3* m,
                           Vec3* H);
  double residual(const Exec& ex, const Vec3* x, const GridView& g, int n, const Vec3* m, Vec3* H);
  double dot(const Exec& ex, const Vec3* a, const Vec3* b, int n);  // over every rank's owned
  MagneticsParams P_;
  Split split_;
  std::unique_ptr<DipoleFieldMethod> field_;
  const Vec3* prepared_x_ = nullptr;  // positions the field method was last prepared for
  int prepared_n_ = -1;
  int n_ = -1;
  Backend b_ = Backend::Cpu;
  Buffer<Vec3> h_, r_, z_, p_, q_;
  Buffer<Vec3> best_;  // CG: the moments of the smallest true residual so far
  Buffer<float> cv_;   // chi_i V per particle (secant chi for the Langevin law)
  Buffer<float> s1_;   // reduction scratch
  double hnorm_ = 0;
};

// Per-run magnetics state owned by the Simulation.
struct SolveRecord {
  long long step = 0;
  int iterations = 0;
  double residual = 0;
  bool converged = true;
};

struct MagneticsState {
  MagneticsState(const std::vector<MagnetSpec>& specs, const MagneticsParams& P,
                 const std::string& field_method);
  ~MagneticsState();  // out of line: DipoleTree is complete in magnetics.cpp
  MagnetSystem system;
  MagnetSet now;  // magnets at the current time
  MagnetizationSolver solver;
  Buffer<Vec3> m;      // moments, A m^2, in particle (sorted) order; follows the particles
  Buffer<Vec3> H;      // total field at the particles, A/m
  Buffer<Vec3> force;  // magnetic force, N
  // magnetics.force = "traction": T = p_m + mu0 Mn^2/2 (Pa) at the free surface above each
  // particle (kernels/magnetic_traction.h); sized on first use
  Buffer<float> traction;
  // The fluid's mutual part from the last solve: with update_every > 1 the moments are held
  // between solves, and so is what they do to each other (the magnets' part is recomputed every
  // step): their force on each other (N) with force = "kelvin", the fluid's own field (A/m) with
  // "traction" (which also fills it every step without held solves: its gradient carries the
  // field to the surface). Follows the particles.
  // |H_ext| over the fluid at the last solve (A/m): held steps scale the held part by it.
  double hext_norm_at_solve = 0;
  Buffer<Vec3> mutual;
  // Whether mutual holds the last solve's part (set where it is computed; cleared when the
  // particles are set anew, at the start and a restore). Across ranks mutual travels with the
  // particles (engine/distributed.cpp) and is always sized, so this decides, alike on every rank.
  bool mutual_valid = false;
  long long solves = 0, unconverged = 0, total_iterations = 0;
  double max_residual = 0;
  std::vector<SolveRecord> history;  // one per solve
  // field_method "tree": the tree of the current positions for field lines and field grids
  // (built on request; mutable: output reads a const Simulation).
  mutable std::unique_ptr<DipoleTree> output_tree;
  int steps_since_solve = 1 << 30;
};

}  // namespace ferro
