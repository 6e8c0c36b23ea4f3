#include "engine/simulation.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/dipole_tree.h"
#include "engine/neighbor_search.h"
#include "engine/scene.h"
#include "engine/stages/registry.h"
#include "engine/stages/seeds.h"  // seed_area_factor: derive_params fills the seeds' parameters too
#include "engine/surface.h"

namespace ferro {

namespace {

// sum_f V W at a wall sample of the first layer under a flat liquid half-space on the lattice
// (the samples continue the fluid's lattice, so the nearest liquid layer is one spacing away).
double wall_wetness_reference(const SphKernel& K, double s, double V) {
  return V * lattice_kernel_sum(K, s, 1);
}

// The ambient term's push per area on the flat free surface of a simple cubic lattice, over
// its pressure p (kernels/ambient_pressure.h: 2 p / rho0^2 sum m (1 - eps f^4) grad W summed
// down a column, times V / s^2): 1.02 without the artificial stress, 0.92 with eps = 0.2 (cubic,
// support 2). The traction stage divides its pressure by it, so that the push is the pressure.
double ambient_push_per_area(const SphKernel& K, const AmbientPressureParams& a, double s,
                             double V) {
  const int R = int(std::ceil(K.H / s));
  double push = 0;
  for (int zi = 0; zi <= R; ++zi)  // the column's particles at depth zi s; neighbours z <= 0
    for (int i = -R; i <= R; ++i)
      for (int j = -R; j <= R; ++j)
        for (int k = -R; k <= R; ++k) {
          const int zj = -zi + k;
          if (zj > 0 || (i == 0 && j == 0 && k == 0)) continue;
          const Vec3 d{float(-i * s), float(-j * s), float(-k * s)};  // x_i - x_j
          const float r = norm(d);
          if (r >= K.H) continue;
          const double w = K.W(r), f = w * a.inv_Wdp;
          push += 2.0 * V * V / (s * s) * (1.0 - a.eps * f * f * f * f) * K.gradW(d, r).z;
        }
  return -push;  // inward, i.e. down the column
}
}  // namespace

namespace {
// Moments I_k = int_0^H r^k C(r) dr of Akinci's cohesion spline.
double cohesion_moment(float H, int k) {
  const SurfaceTensionParams p = SurfaceTensionParams::for_support(H, 1.0f);
  const int n = 4000;
  double I = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * H / n;
    I += std::pow(r, k) * cohesion_spline(float(r), p) * (H / n);
  }
  return I;
}
}  // namespace

double surface_tension_support_factor(KernelType kernel, double support_spacings) {
  // (T / T_Rayleigh)^2 of the n = 2 oscillation of an 8-spacing drop (sigma 0.0728 N/m, WCSPH
  // at 1% density error) with the support-2 calibration alone: where sigma_eff is proportional
  // to gamma, gamma times this brings that drop's period onto Rayleigh's. Measured at 2, 2.5
  // and 3 spacings (CPU, commits f70062428e69 and 27ad3ad0eaf6: cubic -2.0%, +1.5%, +12.3%;
  // Wendland -3.4%, +26.2%, +12.7%); support 2 keeps the Laplace calibration (1). Wendland 2.5
  // is not proportional (1.593 gave -11.1%, 1.363 +6.1%): its node is the power-law secant
  // between those two, 1.436. Checked on drops it was not fitted on (other radii, 4 sigma,
  // supports between the nodes): docs/physics.md.
  static constexpr double kCubic[3] = {1.0, 1.015 * 1.015, 1.123 * 1.123};
  static constexpr double kWendland[3] = {1.0, 1.436, 1.127 * 1.127};
  const double* f = kernel == KernelType::Wendland ? kWendland : kCubic;
  const double u = std::clamp((support_spacings - 2.0) / 0.5, 0.0, 2.0);
  const int k = std::min(int(u), 1);
  return f[k] + (u - k) * (f[k + 1] - f[k]);
}

float surface_tension_gamma(float sigma, float rho0, float H, KernelType kernel,
                            double support_spacings) {
  // Kirkwood-Buff/Fowler surface energy of a pair force gamma m^2 C(r) in a fluid of number
  // density n = rho0/m: sigma = (pi/8) n^2 int r^4 (gamma m^2 C(r)) dr = (pi/8) rho0^2 gamma I4.
  // The curvature term and the discrete sampling change it; kSurfaceTensionCalibration folds
  // that in, fitted on droplets (tests/test_droplet.cpp checks 2 sigma/R), at support 2;
  // surface_tension_support_factor corrects other supports.
  constexpr double kSurfaceTensionCalibration = 3.72;  // droplets at 5-10 s, support 2 s
  return float(sigma * surface_tension_support_factor(kernel, support_spacings) /
               (3.14159265358979 / 8.0 * double(rho0) * rho0 * cohesion_moment(H, 4) *
                kSurfaceTensionCalibration));
}

double ambient_surface_tension_estimate(double p_a, double spacing, double support_spacings) {
  const double t = std::clamp(support_spacings - 2.0, 0.0, 1.0);
  return ((1 - t) * 0.53 + t * 0.19) * p_a * spacing;
}

float cohesion_internal_pressure(float gamma, float rho0, float H) {
  // Virial pressure of the attractive pair force in the bulk: (2 pi / 3) n^2 int r^3 f(r) dr.
  return float(2.0 * 3.14159265358979 / 3.0 * double(rho0) * rho0 * gamma * cohesion_moment(H, 3));
}

// Strength of the wall contact term relative to c^2 (kernels/wall_contact.h).
constexpr double kWallContactKappa = 0.1;
// Ambient pressure over the magnetic pressure bound (derive_params).
constexpr double kAmbientMargin = 1.25;

double magnetic_pressure_bound(const Case& c, const std::vector<Vec3>& fluid_x, double* traction) {
  const MagnetSystem sys(c.magnets);
  std::vector<double> times{0.0};
  for (const MagnetSpec& m : c.magnets)
    for (double t : track_sample_times(m)) times.push_back(t);
  const size_t stride = std::max<size_t>(1, fluid_x.size() / 20000);
  const double chi = c.magnetics.susceptibility, mu0 = 4e-7 * 3.14159265358979;
  // mu0 int_0^H M dh (kernels/magnetic_traction.h, in double).
  const double Ms_law = c.magnetics.law == "langevin" ? c.magnetics.saturation : 0.0;
  const auto pressure = [&](double h) { return fluid_magnetic_pressure<double>(chi, Ms_law, h); };
  // M(h): chi h, or Ms L(3 chi h / Ms).
  const auto magnetization = [&](double h) {
    if (c.magnetics.law != "langevin") return chi * h;
    const double Ms = c.magnetics.saturation, xi = 3 * chi * h / Ms;
    return xi < 1e-4 ? chi * h : Ms * (1 / std::tanh(xi) - 1 / xi);
  };
  // With the magnets' field alone (solver "none") the force is mu0 (m . grad) H_ext, the
  // gradient of that pressure: what drives the fluid is its difference across the fluid at one
  // instant (none in a uniform field), the largest along the magnets' paths. With a mutual
  // solve the fluid's own field adds the surface traction mu0 M^2 / 2 even in a uniform field,
  // so the whole pressure up to the strongest field counts.
  const bool mutual = c.magnetics.solver != "none";
  double pmax = 0, tmax = 0;
  for (double t : times) {
    const MagnetSet set = sys.at(t);
    double hmin = INFINITY, hmax = 0;
    for (size_t i = 0; i < fluid_x.size(); i += stride) {
      const double h = norm(external_field(set, fluid_x[i]));
      hmin = std::min(hmin, h);
      hmax = std::max(hmax, h);
    }
    if (hmax > 0) pmax = std::max(pmax, pressure(hmax) - (mutual ? 0.0 : pressure(hmin)));
    // The largest pull on a free surface: mu0 Mn^2/2 + mu0 int_0^H M dh with the field inside
    // at most the strongest external one (the needle-shaped tip of a tall spike reaches it).
    const double m = magnetization(hmax);
    tmax = std::max(tmax, pressure(hmax) + mu0 * m * m / 2);
  }
  if (traction) *traction = tmax;
  return pmax;
}

Rosensweig case_rosensweig(const Case& c) {
  const double g =
      std::sqrt(double(c.gravity[0]) * c.gravity[0] + double(c.gravity[1]) * c.gravity[1] +
                double(c.gravity[2]) * c.gravity[2]);
  return rosensweig(c.magnetics.susceptibility, c.fluid.density, std::max(1e-6, g),
                    c.fluid.surface_tension,
                    c.magnetics.law == "langevin" ? c.magnetics.saturation : 0.0);
}

SpikeFinder case_spike_finder(const Case& c) {
  const double lo[2] = {c.domain.min[0], c.domain.min[1]};
  const double hi[2] = {c.domain.max[0], c.domain.max[1]};
  return spike_finder(c.fluid.spacing, case_rosensweig(c).wavelength, lo, hi);
}

SimParams derive_params(const Case& c, const std::vector<Vec3>* fluid_x) {
  SimParams P;
  const double s = c.fluid.spacing;
  P.spacing = float(s);
  P.rho0 = float(c.fluid.density);
  const KernelType kt = c.sph.kernel == "wendland" ? KernelType::Wendland : KernelType::Cubic;
  P.kernel = SphKernel::make(kt, float(c.sph.support * s));
  // Mass so that an undisturbed lattice has exactly rho0 (no start-up pressure wave).
  P.mass = float(c.fluid.density / lattice_kernel_sum(P.kernel, s));
  P.gravity = to_vec3(c.gravity);
  P.domain_min = to_vec3(c.domain.min);
  P.domain_max = to_vec3(c.domain.max);

  // Speed of sound: Becker & Teschner choose c so that the largest expected speed v_ref gives
  // a density error eta: c = v_ref / sqrt(eta). v_ref covers free fall over the container
  // height, capillary pressure of the smallest block and initial block speeds.
  const double g = std::sqrt(c.gravity[0] * c.gravity[0] + c.gravity[1] * c.gravity[1] +
                             c.gravity[2] * c.gravity[2]);
  double height = 0;
  if (g > 0)
    for (int a = 0; a < 3; ++a)
      height += std::abs(c.gravity[a] / g) * (c.domain.max[a] - c.domain.min[a]);
  double v2 = 2 * g * height;
  for (const FluidBlock& b : c.fluid.blocks) {
    double r = b.radius;
    if (b.shape == FluidBlock::Shape::Box)
      r = 0.5 * std::min({b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]});
    if (c.fluid.surface_tension > 0 && r > 0)
      v2 = std::max(v2, 2 * c.fluid.surface_tension / (c.fluid.density * std::max(r, s)));
    v2 = std::max(v2, b.velocity[0] * b.velocity[0] + b.velocity[1] * b.velocity[1] +
                          b.velocity[2] * b.velocity[2]);
  }
  P.sigma = float(c.fluid.surface_tension);
  P.surface_tension = P.sigma > 0;
  P.st = SurfaceTensionParams::for_support(P.kernel.H, P.rho0);
  P.st.gamma = P.surface_tension
                   ? surface_tension_gamma(P.sigma, P.rho0, P.kernel.H, kt, c.sph.support)
                   : 0.0f;
  // Cohesion compresses the bulk by its internal (virial) pressure P_int, about 20x the
  // Laplace pressure of a 1 cm drop: c must hold that within the density error as well.
  if (P.surface_tension)
    v2 = std::max(
        v2, double(cohesion_internal_pressure(P.st.gamma, P.rho0, P.kernel.H)) / c.fluid.density);
  // Magnetic pressure: the Kelvin force is balanced by a pressure rise of up to
  // mu0 int_0^H M dh (ferrohydrostatics, Rosensweig 1985 Sec. 5.2), often far above rho g h
  // near a magnet; c must hold that within the density error too.
  double pm = 0, traction = 0;
  if (!c.magnets.empty()) {
    pm = fluid_x ? magnetic_pressure_bound(c, *fluid_x, &traction)
                 : magnetic_pressure_bound(c, sample_fluid(c).x, &traction);
    v2 = std::max(v2, pm / c.fluid.density);
  }
  // Ambient pressure on the free surface (kernels/ambient_pressure.h): with the fluid's own
  // field (a mutual solve) the surface is pulled out by up to `traction`; 1.25 times that
  // carries it with a margin. The liquid then sits at up to p_a + pm (the magnetic pressure
  // near a magnet): c holds that within the density error.
  // The traction route (kernels/magnetic_traction.h) never needs a tension: no ambient stage.
  const bool mutual =
      !c.magnets.empty() && c.magnetics.solver != "none" && c.magnetics.force != "traction";
  P.ambient.p = float(c.fluid.ambient_pressure >= 0 ? c.fluid.ambient_pressure
                                                    : (mutual ? kAmbientMargin * traction : 0.0));
  if (P.ambient.p > 0) v2 = std::max(v2, (pm + P.ambient.p) / c.fluid.density);
  P.ambient_sigma = float(ambient_surface_tension_estimate(P.ambient.p, s, c.sph.support));
  const double v_ref = std::max(std::sqrt(v2), 1e-2);
  P.c = float(c.sph.speed_of_sound > 0 ? c.sph.speed_of_sound
                                       : v_ref / std::sqrt(c.sph.max_density_error));
  P.tait.rho0 = P.rho0;
  P.tait.B = P.rho0 * P.c * P.c / 7.0f;

  const float h = 0.5f * P.kernel.H;  // smoothing length
  P.nu_physical = float(c.fluid.viscosity / c.fluid.density);
  P.visc.nu_fluid = P.nu_physical + float(c.sph.artificial_viscosity) * h * P.c / 10.0f;
  P.visc.nu_boundary = P.nu_physical;
  P.visc.eps_h2 = 0.01f * h * h;

  P.ambient.inv_Wdp = 1.0f / P.kernel.W(P.spacing);
  P.ambient.inv_rho0 = 1.0f / P.rho0;
  P.ambient.inv_wet_ref = float(1.0 / wall_wetness_reference(P.kernel, s, P.mass / P.rho0));

  P.contact.lo = P.domain_min;
  P.contact.hi = P.domain_max;
  P.contact.r0 = float(0.5 * s);
  P.contact.k = float(kWallContactKappa * P.c * P.c / (0.5 * s));

  // Curvature coefficient (m/s^2): gamma m / (125 H^3), which is SPlisHSPlasH's single gamma
  // for water at support 2 s (m/H^3 = 125 kg/m^3 there): the ratio of the two Akinci terms
  // stays the one that implementation is tuned for, independent of resolution.
  P.st.gamma_curv = P.st.gamma * P.mass / (125.0f * P.kernel.H * P.kernel.H * P.kernel.H);

  P.cfl = float(c.time.cfl);
  P.dt_max = float(c.time.dt_max);
  P.max_speed = float(c.solver.max_speed) * P.c;
  P.max_compression = float(c.solver.max_compression);
  P.dfsph.density_tolerance = float(c.sph.density_tolerance);
  P.dfsph.divergence_tolerance = float(c.sph.divergence_tolerance);
  P.dfsph.max_iterations = c.sph.max_iterations;
  P.dfsph.divergence_solve = c.sph.divergence_solve;
  // alpha's denominator of a particle with no neighbours is 0; one full neighbour term is
  // about (m sigma / H)^2: below a millionth of that, alpha = 0.
  const float g1 = P.mass * P.kernel.sigma * P.kernel.inv_H;
  P.dfsph.alpha_eps = 1e-6f * g1 * g1;

  if (!c.magnets.empty()) {
    P.magnetics = true;
    P.mag.law.chi = float(c.magnetics.susceptibility);
    P.mag.law.Ms = c.magnetics.law == "langevin" ? float(c.magnetics.saturation) : 0.0f;
    P.mag.solver = mag_solver_from_name(c.magnetics.solver);
    P.mag.tolerance = float(c.magnetics.tolerance);
    P.mag.max_iterations = c.magnetics.max_iterations;
    P.mag.update_every = c.magnetics.update_every;
    P.mag.theta = float(c.magnetics.theta);
    P.mag.volume = P.mass / P.rho0;  // the particle's share of the fluid volume, m^3
    P.mag.kernel = DipoleKernel::make(P.kernel.H);
    P.traction = c.magnetics.force == "traction";
    P.traction_params.law = P.mag.law;
    P.traction_params.normal_term = P.mag.solver != MagSolver::None;
    {  // T_max away from the side walls: one critical wavelength (kernels/magnetic_traction.h)
      const double g = norm(P.gravity);
      if (g > 0 && c.fluid.surface_tension > 0) {
        P.traction_params.wall_margin =
            float(critical_wavelength(c.fluid.surface_tension, c.fluid.density, g));
        P.traction_params.lo = P.domain_min;
        P.traction_params.hi = P.domain_max;
        const float ga[3] = {P.gravity.x, P.gravity.y, P.gravity.z};
        for (int a = 0; a < 3; ++a) P.traction_params.side[a] = std::abs(ga[a]) < 0.5f * float(g);
      }
    }
    if (P.traction)
      P.traction_params.inv_push =
          float(1.0 / ambient_push_per_area(P.kernel, P.ambient, s, P.mass / P.rho0));
    MagnetSystem sys(c.magnets);
    P.magnets_move = sys.moves();
    // Contact is built when a body, at any of its keyed positions, reaches the container.
    // (within a particle radius s/2 of the container interior, where the penalty acts).
    for (const MagnetSpec& m : c.magnets)
      P.body_contact = P.body_contact || body_reaches_domain(m, c, 0.5 * s);
  }
  if (c.spikes.enabled && P.magnetics && c.spikes.method != "physical") {
    // Defaults in SI (docs/physics.md, "Spikes"): the hexagonal spacing a of the Rosensweig
    // pattern sets the LJ sigma (minimum at sqrt2 sigma = a); epsilon makes the LJ force at
    // d = sigma equal the seed's weight (F(sigma) = 8 eps / sigma); the central-line spring
    // pulls with a tenth of the seed's weight one spacing off the line.
    const double g = std::max(1e-6, double(norm(P.gravity)));
    const Rosensweig ro = case_rosensweig(c);
    P.spikes = true;
    P.seed.alpha = float(c.spikes.alpha);
    P.seed.Mc = float(ro.critical_magnetization);
    P.seed.spacing = float(ro.spacing);
    P.seed.lj.sigma = float(c.spikes.sigma > 0 ? c.spikes.sigma : ro.spacing / std::sqrt(2.0));
    const double weight = c.spikes.alpha * P.mass * g;
    P.seed.lj.eps = float(c.spikes.epsilon > 0 ? c.spikes.epsilon : weight * P.seed.lj.sigma / 8);
    P.seed.lj.cutoff = 2.0f * 1.41421356f * P.seed.lj.sigma;
    P.seed.k_spring =
        float(c.spikes.attraction >= 0 ? c.spikes.attraction : 0.1 * weight / ro.spacing);
    P.seed.ramp_time = float(c.spikes.ramp_time);
    P.seed.area_factor = float(seed_area_factor(P.kernel, s, P.mass / P.rho0));
    P.seed.fixed = c.spikes.method == "fixed";
    P.seed.up = norm(P.gravity) > 0 ? (-1.0f / norm(P.gravity)) * P.gravity : Vec3{0, 0, 1};
    P.spike_beta = float(c.spikes.beta);
    P.spike_refine = float(c.spikes.refine);
    P.spike_aspect = float(c.spikes.aspect);
    P.seed_update_interval = float(c.spikes.update_interval);
    P.seed_max = c.spikes.max_seeds;
    P.seed_count = c.spikes.count;
  }
  return P;
}

Simulation::Simulation(const Case& c, Backend backend, const Comm& comm) : comm_(&comm) {
  exec_.backend = backend;
  if (backend == Backend::Cuda && !cuda_available())
    throw std::runtime_error("backend cuda requested but no CUDA device is available");
  const FluidSample fs = sample_fluid(c);  // once: the parameters and the particles need it
  params_ = derive_params(c, &fs.x);
  params_.ranks = comm.size();
  surface_.mode =
      c.surface.mode == "anisotropic" ? SurfaceMode::Anisotropic : SurfaceMode::Isotropic;
  surface_.smoothing = float(c.surface.smoothing);
  stages_ = build_step(c, params_);
  if (params_.magnetics) {
    // Across ranks the far field comes from the hooks of split_magnetics (the solver's own
    // method is not used): the direct sum over every rank's dipoles, or with the tree the
    // locally essential trees; the method is chosen for the whole fluid, as on one rank.
    const std::string method =
        resolve_field_method(c.magnetics.field_method, int(fs.x.size()), backend);
    split_field_method_ = method;
    mag_ = std::make_unique<MagneticsState>(c.magnets, params_.mag,
                                            comm.distributed() ? std::string("all_pairs") : method);
    mag_->now = mag_->system.at(0.0);
    if (params_.mag.solver == MagSolver::GaussSeidel && backend != Backend::Cpu)
      throw std::runtime_error(
          "magnetics.solver = \"gauss-seidel\" runs on the CPU backend only (use --backend cpu, "
          "or solver = \"cg\")");
  }
  if (params_.spikes) {
    seeds_ = std::make_unique<SeedState>();
    seeds_->capacity = params_.seed_max;
    seeds_from_host(*seeds_, backend, SeedHost{});
  }
  if (c.sph.solver == "dfsph") dfsph_ = std::make_unique<DfsphState>();
  if (c.spikes.enabled && c.spikes.method == "physical") {
    // The critical wavelength of the linear theory sets the finder's scale (the case loader
    // has checked that the spacing resolves it); the walls are the container's.
    pattern_on_ = true;
    pattern_finder_ = case_spike_finder(c);
    pattern_margin_ = case_rosensweig(c).wavelength;
  }
  for (const StageEntry* s : stages_) timing_.push_back({s->name, 0.0, 0});
  init_particles(c, fs);
  if (!distributed()) rank_devices_ = {device_name(backend)};
  if (distributed()) {
    const std::string no = distributed_unsupported(c);
    if (!no.empty())
      throw std::runtime_error(no +
                               " does not run across MPI ranks yet (issue 19); run it on one "
                               "rank");
    init_split();
    if (mag_ && params_.mag.solver != MagSolver::None) split_magnetics();
    keep_own(carried_host());
  }
  // The registry's start-up stages once before the first frame, so frame 0 (and its surface)
  // shows the real state: sorted particles, densities (DFSPH's p stays 0 until the first
  // density solve), and the solved H and M. The first step's own sort of sorted particles
  // changes nothing.
  for (const StageEntry* s : stages_)
    if (s->at_start) s->run(*this);
  if (mag_) mag_->force.zero();
  // Viscous and capillary limits do not change during a run: fold them into dt_limit_.
  const double h = 0.5 * params_.kernel.H;
  const double inf = std::numeric_limits<double>::infinity();
  fixed_bound_[kDtMax] = params_.dt_max;
  fixed_bound_[kViscous] = params_.visc.nu_fluid > 0 ? 0.125 * h * h / params_.visc.nu_fluid : inf;
  fixed_bound_[kCapillary] =
      params_.surface_tension
          ? 0.25 * std::sqrt(params_.rho0 * h * h * h / (2 * 3.14159265358979 * params_.sigma))
          : inf;
  dt_limit_ = inf;
  for (int b = kDtMax; b <= kCapillary; ++b)
    if (fixed_bound_[b] < dt_limit_) dt_limit_ = fixed_bound_[b], dt_limit_bound_ = DtBound(b);
}

const char* Simulation::dt_bound_name(int b) {
  static const char* names[kDtBounds] = {"dt_max", "viscous",  "capillary",
                                         "seeds",  "velocity", "acceleration"};
  return b >= 0 && b < kDtBounds ? names[b] : "?";
}

Simulation::~Simulation() = default;

PointCloud Simulation::surface_cloud(float cube, float iso) const {
  return ferro::surface_cloud(surface_mesh(cube, iso));
}

SurfaceMesh Simulation::surface_mesh(float cube, float iso) const {
  if (distributed()) return distributed_surface_mesh(cube, iso);
  const GridView g = fluid_.grid.view(fluid_.x.data());
  SurfaceOptions o = surface_;
  o.cube = cube;
  o.iso = iso;
  return reconstruct_surface(exec_, g, fluid_.x.data(), fluid_.rho.data(), fluid_.n, params_.mass,
                             params_.kernel, o);
}

FluidDipoles Simulation::fluid_dipoles() const {
  FluidDipoles d;
  if (!mag_ || params_.mag.solver == MagSolver::None) return d;
  d.k = params_.mag.kernel;
  if (distributed()) {  // the whole fluid, on rank 0 (a collective at the step's first call)
    const WholeFluid& w = whole_fluid();
    d.x = w.x.data();
    d.m = w.m.data();
    d.n = w.n;
    if (let_ && d.n > 0) {  // the whole fluid's tree for its field lines and grids
      if (!mag_->output_tree) mag_->output_tree = std::make_unique<DipoleTree>();
      mag_->output_tree->build(exec_, d.x, d.n);
      mag_->output_tree->set_moments(exec_, d.m);
      d.tree = mag_->output_tree->view(let_->theta());
    }
    return d;
  }
  d.x = fluid_.x.data();
  d.m = mag_->m.data();
  d.n = fluid_.n;
  // The tree of the solve may predate this step's motion: a tree of the positions now.
  if (const auto* bh = dynamic_cast<const DipoleField_BarnesHut*>(&mag_->solver.field_method())) {
    if (!mag_->output_tree) mag_->output_tree = std::make_unique<DipoleTree>();
    mag_->output_tree->build(exec_, d.x, d.n);
    mag_->output_tree->set_moments(exec_, d.m);
    d.tree = mag_->output_tree->view(bh->theta());
  }
  return d;
}

std::string Simulation::field_method_name() const {
  if (let_) return let_->name();
  return mag_ ? mag_->solver.field_method().name() : "";
}

void Simulation::init_particles(const Case& c, const FluidSample& fs) {
  const Backend b = exec_.backend;
  const float s = params_.spacing;
  // Wall layers cover the whole support of a fluid particle at the wall, plus one layer for
  // particles pressed into it: ceil(support) layers.
  const int layers = std::max(1, static_cast<int>(std::ceil(c.sph.support - 1e-6)));
  WallSample wall = sample_walls(c, layers);

  // One grid for fluid and walls: the domain plus the wall layers plus one cell of margin.
  const float H = params_.kernel.H;
  const float margin = layers * s + H;
  const Vec3 lo = params_.domain_min - make_vec3(margin, margin, margin);
  const Vec3 hi = params_.domain_max + make_vec3(margin, margin, margin);
  // Half-support cells for large supports (fewer candidates); at support 2 s the finer cell
  // table would cost more bytes per particle (+107 B on the dam break) than it saves time.
  const int reach = c.sph.support >= 3.0 ? 2 : 1;
  const GridParams g = make_grid(lo, hi, H, reach);

  fluid_.n = static_cast<int>(fs.x.size());
  const int n = fluid_.n;
  n_global_ = n_owned_ = n;
  fluid_.x.from_host(b, fs.x);
  fluid_.v.from_host(b, fs.v);
  std::vector<int32_t> ids(n);
  for (int i = 0; i < n; ++i) ids[i] = i;
  fluid_.id.from_host(b, ids);
  fluid_.a.reset(b, n);
  fluid_.a.zero();
  fluid_.rho.reset(b, n);
  fluid_.p.reset(b, n);
  fluid_.rho.zero();
  fluid_.p.zero();
  fluid_.scratch1.reset(b, n);
  fluid_.scratch2.reset(b, n);
  fluid_.tmp3.reset(b, n);
  fluid_.tmpi.reset(b, n);
  if (params_.surface_tension) {
    fluid_.normal.reset(b, n);
    fluid_.normal.zero();
  }
  if (dfsph_) {
    for (Buffer<float>* v : {&dfsph_->alpha, &dfsph_->kappa, &dfsph_->kappa_v}) {
      v->reset(b, n);
      v->zero();
    }
  }
  if (mag_) {
    for (Buffer<Vec3>* v : {&mag_->m, &mag_->H, &mag_->force}) {
      v->reset(b, n);
      v->zero();
    }
  }
  fluid_.grid.params = g;

  // Magnet bodies that reach the container are solids: boundary particles in their outer
  // layers, moved with the magnet when it has keyframes.
  n_wall_ = static_cast<int>(wall.x.size());
  if (mag_) {
    for (int k = 0; k < mag_->system.size(); ++k) {
      const MagnetSpec& spec = mag_->system.track(k).spec();
      if (!body_reaches_domain(spec, c, H)) continue;
      const BodySample bs = sample_body(spec, s, layers);
      const Vec3d p0 = mag_->system.track(k).position(0.0);
      const Vec3 pos = to_vec3(p0);
      const bool moves = mag_->system.track(k).moves();
      for (size_t i = 0; i < bs.offset.size(); ++i) {
        // Outside the container the walls are the solid already: a static body keeps only
        // its samples inside; a moving one keeps all and switches them on inside (psi > 0).
        if (!moves && !inside_domain(pos + bs.offset[i])) continue;
        wall.x.push_back(pos + bs.offset[i]);
        wall.volume.push_back(bs.volume[i]);
        body_owner_.push_back(k);
        body_offset_.push_back(bs.offset[i]);
        body_volume_.push_back(bs.volume[i]);
      }
      bodies_move_ = bodies_move_ || moves;
    }
  }
  boundary_.n = static_cast<int>(wall.x.size());
  boundary_.grid.params = g;
  // Psi_b = rho0 V_b with V_b the sample's cell volume, in the fluid's mass calibration
  // (m = rho0 / lattice sum of W), so a wall continues the fluid lattice exactly.
  boundary_host_psi_.resize(boundary_.n);
  const double m_per_volume = boundary_mass_per_volume();
  for (int i = 0; i < boundary_.n; ++i)
    boundary_host_psi_[i] = float(m_per_volume * wall.volume[i]);
  boundary_host_x_ = wall.x;
  if (bodies_move_)
    move_bodies(0.0);
  else
    sort_boundary();
  if (!bodies_move_) {  // the boundary's sort scratch is not needed after this
    boundary_.grid.key.release();
    boundary_.grid.rank.release();
    boundary_.grid.perm.release();
    boundary_.grid.count.release();
    boundary_host_x_.clear();
    boundary_host_psi_.clear();
  }
  synchronize(b);
}

bool Simulation::inside_domain(Vec3 x) const {
  const Vec3 lo = params_.domain_min, hi = params_.domain_max;
  return x.x >= lo.x && x.y >= lo.y && x.z >= lo.z && x.x <= hi.x && x.y <= hi.y && x.z <= hi.z;
}

void Simulation::sort_boundary() {
  const Backend b = exec_.backend;
  Buffer<Vec3> raw;
  Buffer<float> raw_psi;
  raw.from_host(b, boundary_host_x_);
  raw_psi.from_host(b, boundary_host_psi_);
  boundary_.x.reset(b, boundary_.n);
  boundary_.psi.reset(b, boundary_.n);
  sort_by_cell(exec_, boundary_.grid, raw.data(), boundary_.n);
  if (boundary_.n > 0) {
    gather(exec_, boundary_.grid.perm.data(), raw.data(), boundary_.x.data(), boundary_.n);
    gather(exec_, boundary_.grid.perm.data(), raw_psi.data(), boundary_.psi.data(), boundary_.n);
  }
}

void Simulation::move_bodies(double t) {
  if (!bodies_move_) return;
  std::vector<Vec3> pos(mag_->system.size());
  for (int k = 0; k < mag_->system.size(); ++k) {
    const Vec3d p = mag_->system.track(k).position(t);
    pos[k] = to_vec3(p);
  }
  const double m_per_volume = boundary_mass_per_volume();
  int active = 0;
  for (size_t i = 0; i < body_owner_.size(); ++i) {
    const Vec3 x = pos[body_owner_[i]] + body_offset_[i];
    boundary_host_x_[n_wall_ + i] = x;
    const bool in = inside_domain(x);
    active += in;
    boundary_host_psi_[n_wall_ + i] = in ? float(m_per_volume * body_volume_[i]) : 0;
  }
  // A body wholly outside the container, now and at the last sort, adds nothing (psi = 0): its
  // stale sorted copy may stay, and the re-sort is skipped.
  if (active == 0 && bodies_active_ == 0 && sorted_once_) return;
  bodies_active_ = active;
  sorted_once_ = true;
  sort_boundary();
}

void Simulation::step(double t_limit) {
  if (t_limit <= t_) return;
  t_limit_ = t_limit;
  for (size_t k = 0; k < stages_.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    stages_[k]->run(*this);
    synchronize(exec_.backend);
    timing_[k].seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    timing_[k].calls++;
  }
  t_ = (t_limit - t_ - dt_ <= 1e-12 * std::max(1.0, t_limit)) ? t_limit : t_ + dt_;
  steps_++;
}

std::vector<std::string> Simulation::stage_names() const {
  std::vector<std::string> v;
  for (const StageEntry* s : stages_) v.push_back(s->name);
  return v;
}

template <class T>
std::vector<T> Simulation::by_id(const Buffer<T>& b) const {
  if (distributed()) return gathered_by_id(b);
  const std::vector<T> h = b.to_host();
  const std::vector<int32_t> id = fluid_.id.to_host();
  std::vector<T> out(h.size());
  for (size_t i = 0; i < h.size(); ++i) out[id[i]] = h[i];
  return out;
}

std::vector<Vec3> Simulation::positions() const { return by_id(fluid_.x); }
std::vector<Vec3> Simulation::velocities() const { return by_id(fluid_.v); }
std::vector<float> Simulation::densities() const { return by_id(fluid_.rho); }
std::vector<float> Simulation::pressures() const { return by_id(fluid_.p); }

double Simulation::kinetic_energy() const {
  double e = 0;
  for (const Vec3& v : velocities()) e += 0.5 * params_.mass * norm2(v);
  return e;
}

size_t Simulation::device_bytes() const { return mem::bytes_in_use(exec_.backend); }

namespace {
void add_vec3(PointCloud& pc, const char* name, const std::vector<Vec3>& v) {
  PointArray a;
  a.name = name;
  a.components = 3;
  a.f32.resize(3 * v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    a.f32[3 * i] = v[i].x;
    a.f32[3 * i + 1] = v[i].y;
    a.f32[3 * i + 2] = v[i].z;
  }
  pc.arrays.push_back(std::move(a));
}
PointCloud cloud_at(const std::vector<Vec3>& x) {
  PointCloud pc;
  pc.xyz.resize(3 * x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    pc.xyz[3 * i] = x[i].x;
    pc.xyz[3 * i + 1] = x[i].y;
    pc.xyz[3 * i + 2] = x[i].z;
  }
  return pc;
}
void add_f32(PointCloud& pc, const char* name, std::vector<float> v) {
  PointArray a;
  a.name = name;
  a.f32 = std::move(v);
  pc.arrays.push_back(std::move(a));
}
void add_i32(PointCloud& pc, const char* name, std::vector<int32_t> v) {
  PointArray a;
  a.name = name;
  a.is_int = true;
  a.i32 = std::move(v);
  pc.arrays.push_back(std::move(a));
}
}  // namespace

PointCloud Simulation::fluid_cloud(const std::vector<std::string>& fields) const {
  return fluid_points(fields, false);
}

PointCloud Simulation::fluid_piece(const std::vector<std::string>& fields) const {
  return fluid_points(fields, distributed());
}

PointCloud Simulation::fluid_points(const std::vector<std::string>& fields, bool piece) const {
  const auto vec = [&](const Buffer<Vec3>& b) { return piece ? owned_values(b) : by_id(b); };
  const std::vector<Vec3> x = vec(fluid_.x);
  PointCloud pc = cloud_at(x);
  add_i32(pc, "kind", std::vector<int32_t>(x.size(), 0));  // 0 fluid (2: seed, later)
  for (const std::string& f : fields) {
    if (f == "velocity")
      add_vec3(pc, "velocity", vec(fluid_.v));
    else if (f == "density")
      add_f32(pc, "density", piece ? owned_values(fluid_.rho) : densities());
    else if (f == "pressure")
      add_f32(pc, "pressure", piece ? owned_values(fluid_.p) : pressures());
    else if (f == "acceleration")
      add_vec3(pc, "acceleration", vec(fluid_.a));
    else if (f == "H" && mag_)
      add_vec3(pc, "H", vec(mag_->H));
    else if (f == "M" && mag_) {
      std::vector<Vec3> m = vec(mag_->m);
      for (Vec3& v : m) v = (1.0f / params_.mag.volume) * v;
      add_vec3(pc, "M", m);
    } else if (f == "magnetic_force" && mag_)
      add_vec3(pc, "magnetic_force", vec(mag_->force));
    else if (f == "id") {
      std::vector<int32_t> id(x.size());
      if (piece)
        id = owned_values(fluid_.id);
      else
        for (size_t i = 0; i < id.size(); ++i) id[i] = int32_t(i);
      add_i32(pc, "id", std::move(id));
    }
  }
  return pc;
}

PointCloud Simulation::boundary_cloud() const {
  const std::vector<Vec3> x = boundary_.x.to_host();
  PointCloud pc = cloud_at(x);
  add_i32(pc, "kind", std::vector<int32_t>(x.size(), 1));  // 1 boundary
  add_f32(pc, "psi", boundary_.psi.to_host());
  return pc;
}

}  // namespace ferro

namespace ferro {

void Simulation::record_spike_pattern(double wall_s) {
  if (!pattern_on_) return;
  const std::vector<Vec3> x = positions();
  PatternFrame p{t_,
                 wall_s,
                 surface_relief(x, pattern_finder_, pattern_margin_),
                 find_spikes(x, pattern_finder_),
                 {}};
  p.stats = pattern_stats(p.tips, pattern_finder_, pattern_margin_);
  pattern_frames_.push_back(std::move(p));
}

}  // namespace ferro
