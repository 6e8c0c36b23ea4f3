// The case `ferro run` uses when no case file is given: spikes on a small ferrofluid layer as a
// magnet rises under it, about a minute and a half on two CPU cores. Keys are documented in
// cases/README.md.
#include "io/case.h"

namespace ferro {

const char* default_case_text() {
  return R"toml(# Built-in default case: spikes rising on a ferrofluid as a magnet approaches from below
# (paper Fig. 7, at a size for two CPU cores: about a minute and a half). The full-resolution scenes are in
# cases/ (magnet_approach.toml and others, sized for a GPU).
name = "default_spikes"
gravity = [0, 0, -9.81]

[time]
end = 0.35       # s
dt_max = 1e-3    # s
cfl = 0.4

[output]
# dir left empty: runs/<name>
fps = 20
fields = ["velocity", "density", "H", "M"]
format = "vtu"

[domain]         # container interior, m
min = [0, 0, 0]
max = [0.05, 0.05, 0.03]

[fluid]          # an oil-based ferrofluid (EFH-1-like)
spacing = 0.002  # m: 25 x 25 x 3 = 1875 particles
density = 1210   # kg/m^3
viscosity = 0.006
surface_tension = 0.029

[[fluid.block]]
min = [0, 0, 0]
max = [0.05, 0.05, 0.006]

[[magnet]]       # NdFeB bar under the container, rising
kind = "bar"
name = "rising"
position = [0.025, 0.025, -0.09]
size = [0.03, 0.03, 0.02]
magnetization = [0, 0, 2e5]   # A/m

[[magnet.key]]
t = 0.02
position = [0.025, 0.025, -0.09]

[[magnet.key]]
t = 0.25
position = [0.025, 0.025, -0.011]   # top face 1 mm under the floor

[magnetics]      # induced magnetization (all pairs, conjugate gradients) every 40 steps
susceptibility = 1.6
law = "langevin"
saturation = 3.5e4
solver = "cg"
tolerance = 1e-3
update_every = 40

[fieldlines]
count = 16

[surface]        # the liquid surface, with spikes mapped onto it (surface.pvd)
mode = "anisotropic"   # Yu & Turk kernels: a smoother base at this coarse spacing
cube = 0.5

[spikes]         # seeds (seeds.pvd): their count follows the Rosensweig critical field
beta = 1.2e-7    # m^2/A, spike amplitude per |H| (an artistic scale, paper Eq. 4): tall spikes
)toml";
}

}  // namespace ferro
