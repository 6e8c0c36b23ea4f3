// The case file (TOML) as a validated C++ structure. SI units throughout.
// Every key is documented in cases/README.md; load_case() rejects anything else.
#pragma once
#include <array>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ferro {

using Vec3d = std::array<double, 3>;

// A case-file error: printed as `file:line:col: key: message` (exit code 2).
struct CaseError : std::runtime_error {
  std::string file;
  int line = 0, column = 0;
  std::string key, message;
  CaseError(std::string file_, int line_, int col_, std::string key_, std::string msg_);
};

struct FluidBlock {
  enum class Shape { Box, Sphere } shape = Shape::Box;
  Vec3d min{0, 0, 0}, max{0, 0, 0};  // box, metres
  Vec3d center{0, 0, 0};             // sphere, metres
  double radius = 0;                 // sphere, metres
  Vec3d velocity{0, 0, 0};           // initial velocity, m/s
};

// One keyframe of a magnet's motion ([[magnet.key]]): absolute time and the values it sets.
// A value the key leaves out holds the magnet's own (the [[magnet]] table's) value.
struct MagnetKey {
  double t = 0;                        // s
  std::optional<Vec3d> position;       // m
  std::optional<Vec3d> moment;         // A m^2 (dipole)
  std::optional<Vec3d> magnetization;  // A/m (bar)
  std::optional<Vec3d> field;          // A/m (uniform)
};

// An external magnet ([[magnet]]). Fields of all magnets add.
struct MagnetSpec {
  enum class Kind { Dipole, Bar, Uniform } kind = Kind::Dipole;
  std::string name;              // optional label (output, messages)
  Vec3d position{0, 0, 0};       // m: dipole centre / bar centre
  Vec3d moment{0, 0, 1};         // A m^2, dipole; its direction is the magnet's axis
  double radius = 0;             // m, dipole body (a sphere); 0 = a point dipole, no body
  Vec3d size{0, 0, 0};           // m, bar edge lengths along its local x, y, z
  Vec3d magnetization{0, 0, 0};  // A/m, bar, world frame
  Vec3d axis{0, 0, 1};           // bar's local z axis (world frame); default: along magnetization
  Vec3d field{0, 0, 0};          // A/m, uniform
  std::vector<MagnetKey> keys;   // strictly increasing t
};

struct Case {
  std::string name;
  std::string source_path;             // file it came from ("<embedded>" for the built-in default)
  std::string source_text;             // the TOML text as read (before --set overrides)
  std::vector<std::string> overrides;  // the --set key=value strings applied, in order

  // [quality] preset: defaults for the accuracy knobs (io/case_schema.cpp kPresets; values measured
  // in docs/accuracy.md). Keys set in the case or by --set override it. "" = no preset.
  struct Quality {
    std::string preset;
  } quality;

  struct Time {
    double end = 1.0;      // s; 0 writes the initial frame only
    double dt_max = 1e-3;  // s, upper bound of the adaptive step
    double cfl = 0.4;      // Courant number of the adaptive step
  } time;

  struct Output {
    std::string dir;  // empty: "runs/<name>"
    double fps = 30;  // frames per simulated second
    std::vector<std::string> fields{"velocity", "density", "pressure"};
    std::string format = "vtu";  // "vtu" | "vtp"
    // The surface (with its spikes) also as a mesh sequence for Blender and Houdini, one file a
    // frame in DIR/mesh/: "ply" (binary, per-vertex normal, velocity and |H|), "obj" (positions
    // and normals) or "none". Needs [surface].
    std::string mesh = "none";
    // Simulated seconds between checkpoints (DIR/checkpoints/*.h5); absent = a tenth of
    // time.end, 0 = none. Checkpoints land on output frames.
    std::optional<double> checkpoint_every;
    int checkpoint_keep = 3;  // newest checkpoints kept
  } output;

  // What a run does when a step goes unstable, and what counts as unstable.
  struct Solver {
    std::string on_instability = "abort";  // "abort" (exit 3) | "retry" (halve dt, go back)
    int max_retries = 3;                   // retries in a row before giving up
    double max_speed = 1.0;                // a particle faster than this many speeds of sound
    double max_compression = 0.5;          // rho/rho0 - 1 above this at any particle
  } solver;

  struct Domain {
    Vec3d min{0, 0, 0}, max{1, 1, 1};  // container interior, metres
  } domain;

  Vec3d gravity{0, 0, -9.81};  // m/s^2

  struct Fluid {
    double spacing = 0.01;       // m, initial particle spacing
    double density = 1000;       // kg/m^3, rest density
    double viscosity = 1e-3;     // Pa*s, dynamic
    double surface_tension = 0;  // N/m (sigma); 0 builds no surface-tension stage
    // Pa, ambient pressure on the free surface (kernels/ambient_pressure.h); < 0: absent,
    // derived from the magnets (1.25 x the magnetic pressure bound with a mutual solve, else 0).
    double ambient_pressure = -1;
    // Largest start density over rest density - 1 where blocks meet (relative); a start above
    // it is refused: overlapping lattices put particles closer than a spacing.
    double max_start_compression = 0.01;
    std::vector<FluidBlock> blocks;
  } fluid;

  struct Sph {
    std::string solver = "wcsph";        // "wcsph" (Becker & Teschner 2007) | "dfsph" (Bender &
                                         // Koschier 2015)
    std::string kernel = "cubic";        // "cubic" | "wendland"
    double support = 2.0;                // kernel support radius in units of fluid.spacing
    double speed_of_sound = 0;           // m/s; 0 = derived (10x the largest expected speed)
    double artificial_viscosity = 0.02;  // Monaghan alpha (dimensionless)
    double max_density_error = 0.01;     // relative; sets c = v_ref/sqrt(this) (Becker & Teschner)
    // DFSPH only: average relative density error of the density solve; average relative
    // density change per step of the divergence solve (SPlisHSPlasH's default, 0.1%).
    double density_tolerance = 1e-3;
    double divergence_tolerance = 1e-3;
    int max_iterations = 100;      // per solve
    bool divergence_solve = true;  // false: the density solve only
  } sph;

  std::vector<MagnetSpec> magnets;  // [[magnet]]; none builds no magnetic stage

  struct Magnetics {
    double susceptibility = 1.0;             // chi (dimensionless), linear M = chi H
    std::string law = "linear";              // "linear" | "langevin"
    double saturation = 0;                   // A/m, Ms of the Langevin law (required with it)
    std::string solver = "cg";               // "none" | "jacobi" | "cg" | "gauss-seidel"
    double tolerance = 1e-4;                 // relative residual of the magnetization solve
    int max_iterations = 200;                // per solve
    int update_every = 1;                    // steps between solves (warm-started)
    std::string field_method = "all_pairs";  // "all_pairs" | "tree" (Barnes-Hut) | "auto"
    double theta = 0.3;                      // tree: opening angle (smaller = more accurate)
    // "kelvin": the Kelvin body force (pairs, Eq. A5) with the ambient pressure; "traction": the
    // magnetic stress as a free-surface pressure (kernels/magnetic_traction.h)
    std::string force = "kelvin";
  } magnetics;

  // Free-surface reconstruction for output (DIR/surface.pvd); present = on.
  struct Surface {
    bool enabled = false;
    std::string mode = "isotropic";  // "isotropic" or "anisotropic" (Yu & Turk 2010)
    double cube = 0.5;               // grid cell edge, in fluid spacings
    double iso = 0.5;                // level of the colour field sum (m/rho) W
    double smoothing = 0.9;          // anisotropic: Laplacian smoothing lambda of the centres
  } surface;

  // Spikes (paper Sec. 3): seeds on the surface and the spike shape mapped at each; present = on.
  // Defaults and their physics: cases/README.md and docs/physics.md.
  struct Spikes {
    bool enabled = false;
    std::string method = "dynamic";  // "dynamic" (Ishikawa 2013) | "fixed" (Ishikawa 2012)
    double alpha = 0.9;              // seed mass / fluid particle mass
    double beta = 5e-8;              // m^2/A: spike amplitude C0 = beta |H| (Eq. 4)
    double sigma = 0;                // m, LJ sigma; 0 = a / sqrt(2), a the Rosensweig spacing
    double epsilon = 0;              // J, LJ depth; 0 = alpha m g sigma / 8 (force ~ seed weight)
    double attraction = -1;          // N/m, pull to the central field line; < 0 = 0.1 alpha m g / a
    double ramp_time = 0.05;         // s, a seed's weight ramps in and out over this
    double update_interval = 0.01;   // s between seed count updates (spawn / retire)
    int max_seeds = 4096;            // hard cap
    int count = 0;                   // method "fixed": number of seeds; 0 = the rule at t = 0
    double refine = 16;              // surface edges near a spike <= wavelength / refine
    double aspect = 0.8;             // cap: spike tip height 3 C0 <= aspect * its spacing d
    bool undisplaced = false;        // also write DIR/surface_undisplaced.pvd
  } spikes;

  struct FieldLines {
    bool enabled = false;      // true when [fieldlines] is present (and magnets exist)
    std::vector<Vec3d> seeds;  // explicit seed points, m; empty = automatic
    int count = 24;            // automatic seeds per magnet
    double length = 0;         // m, max length per direction; 0 = 4x the bounds diagonal
    std::optional<std::array<Vec3d, 2>> bounds;  // stop box; default: domain + magnets, grown
    double fps = 0;                    // frames per second of fieldlines.pvd; 0 = output.fps
    std::array<int, 3> grid{0, 0, 0};  // > 0: also sample H on this grid (field.pvd of .vti)
  } fieldlines;

  // The camera of the pictures (scripts/render.py reads it from run.json); absent: render.py
  // frames the container, the magnet bodies and the liquid from the front-left, above.
  struct View {
    bool enabled = false;        // true when [view] is present
    Vec3d position{0, 0, 0};     // m, the camera
    Vec3d focal_point{0, 0, 0};  // m, what it looks at
    Vec3d up{0, 0, 1};           // the picture's up direction
    double view_angle = 30;      // degrees, vertical field of view
  } view;
};

// Loads, applies `overrides` ("key=value", TOML value syntax, arrays of tables by index:
// `fluid.block[0].min=[0,0,0]`), validates. Throws CaseError. Writes nothing.
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {});
// Same, from text (used for the embedded default case; `name_for_errors` stands for the file).
Case load_case_text(const std::string& text, const std::string& name_for_errors,
                    const std::vector<std::string>& overrides = {});

// The knob values a [quality] preset sets, as --set overrides ("time.cfl=0.6", ...), in the
// order applied; empty for an unknown preset. `ferro bench accuracy` measures presets with them
// (as overrides, so that the case's own keys do not mask the preset).
std::vector<std::string> quality_preset_overrides(const std::string& preset);

// A bar's local frame {ex, ey, ez} from its axis (ez): ex = normalize(y x ez), or
// normalize(ez x x) when the axis is along y; an axis of +z gives the world axes.
std::array<Vec3d, 3> bar_local_axes(const Vec3d& axis);

// The default case embedded in the binary (`ferro run` with no case file).
const char* default_case_text();

// Particle count the case will create (fluid + boundary estimate), computed without allocating.
struct ParticleEstimate {
  double fluid = 0, boundary = 0;
};
ParticleEstimate estimate_particles(const Case& c);
// Lattice points of a fluid block along one axis (box side or sphere diameter `length`), the
// rule engine/scene.cpp samples with: floor(L/s) for a box, round(2r/s) for a sphere.
double block_lattice_points(double length, double spacing, bool box);

// The fluid particles' start positions, the one sampling rule (engine/scene.cpp's sample_fluid
// and the start-density check below both read it): each block's lattice of
// block_lattice_points() at lo + (i + 1/2) s, a sphere's points with |p - c| <= r, and no point
// within s/2 of a wall or of an earlier point (an earlier block's, where blocks overlap). `emit`
// gets each point (rounded to float, as the particles store it) and its block, in block order.
// With `lo`, `hi` only the lattice points within [lo, hi] are visited (and compared).
void for_each_fluid_point(const Case& c, const double* lo, const double* hi,
                          const std::function<void(const float* x, int block)>& emit);

// The fluid-only start density, over the rest density, at the sampled particles where blocks
// meet (within a kernel support of each other), on the sampling rule of engine/scene.cpp; 1
// with fewer than two blocks (one lattice is exact). *block gets the block of the densest
// particle and *other an earlier block it meets there (both -1 when none).
double max_start_density_ratio(const Case& c, int* block, int* other);

}  // namespace ferro
