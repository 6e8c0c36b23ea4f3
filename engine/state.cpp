// Host copies of the seed state, for output, checkpoints and the seed count's host decisions.
#include "engine/state.h"

namespace ferro {

SeedHost seeds_to_host(const SeedState& s) {
  SeedHost h;
  auto take = [&](const auto& b, auto& out) {
    auto all = b.to_host();
    all.resize(s.n);
    out = std::move(all);
  };
  take(s.x, h.x);
  take(s.v, h.v);
  take(s.H, h.H);
  take(s.normal, h.normal);
  take(s.anchor, h.anchor);
  take(s.w, h.w);
  take(s.rate, h.rate);
  take(s.Mrel, h.Mrel);
  take(s.rho, h.rho);
  take(s.id, h.id);
  return h;
}

void seeds_from_host(SeedState& s, Backend b, const SeedHost& h) {
  // h.n() <= capacity: spawns stop at max_seeds, a restore checks it (Simulation::restore).
  s.n = h.n();
  auto put = [&](auto& buf, auto v) {
    v.resize(s.capacity);
    buf.from_host(b, v);
  };
  put(s.x, h.x);
  put(s.v, h.v);
  put(s.H, h.H);
  put(s.normal, h.normal);
  put(s.anchor, h.anchor);
  put(s.w, h.w);
  put(s.rate, h.rate);
  put(s.Mrel, h.Mrel);
  put(s.rho, h.rho);
  put(s.id, h.id);
  s.a.reset(b, s.capacity);  // written by the forces stage before it is read
  s.speed.reset(b, s.capacity);
  s.accel.reset(b, s.capacity);
}

}  // namespace ferro
