// Simulation state to and from a checkpoint (io/checkpoint.h stores it in HDF5).
#include <cstring>

#include "engine/simulation.h"

namespace ferro {

namespace {
std::vector<float> flat(const std::vector<Vec3>& v) {
  std::vector<float> f(3 * v.size());
  if (!v.empty()) std::memcpy(f.data(), v.data(), f.size() * sizeof(float));
  return f;
}
std::vector<Vec3> unflat(const std::vector<float>& f) {
  std::vector<Vec3> v(f.size() / 3);
  if (!v.empty()) std::memcpy(v.data(), f.data(), v.size() * sizeof(Vec3));
  return v;
}
const std::vector<float>& need(const CheckpointData& d, const char* k, size_t n) {
  auto it = d.f32.find(k);
  if (it == d.f32.end() || it->second.size() != n)
    throw CheckpointError(std::string("checkpoint array '") + k +
                          "' is missing or has the wrong size");
  return it->second;
}
}  // namespace

CheckpointData Simulation::checkpoint() const { return checkpoint_impl(false); }

CheckpointData Simulation::checkpoint_piece() const { return checkpoint_impl(distributed()); }

// piece: this rank's owned particles only (their ids, in local order), for the split files of
// a run across ranks; else the whole fluid in id order (gathered across ranks).
CheckpointData Simulation::checkpoint_impl(bool piece) const {
  CheckpointData d;
  d.scalars["format_version"] = 1;
  d.scalars["t"] = t_;
  d.scalars["dt"] = dt_;
  d.scalars["steps"] = double(steps_);
  d.scalars["dt_scale"] = dt_scale_;
  for (int b = 0; b < kDtBounds; ++b)
    d.scalars[std::string("dt_bound_steps_") + dt_bound_name(b)] = double(bound_steps_[b]);
  d.scalars["fluid_n"] = double(n_global_);
  if (piece) {
    d.f32["x"] = flat(owned_values(fluid_.x));
    d.f32["v"] = flat(owned_values(fluid_.v));
    d.i32["id"] = owned_values(fluid_.id);
    d.scalars["pieces"] = comm_->size();
    d.scalars["piece"] = comm_->rank();
    d.scalars["piece_n"] = double(n_owned_);
  } else if (distributed()) {  // the whole fluid in id order, as one rank would store it
    d.f32["x"] = flat(positions());
    d.f32["v"] = flat(velocities());
    std::vector<int32_t> id(static_cast<size_t>(n_global_));
    for (size_t i = 0; i < id.size(); ++i) id[i] = int32_t(i);
    d.i32["id"] = id;
  } else {
    d.f32["x"] = flat(fluid_.x.to_host());
    d.f32["v"] = flat(fluid_.v.to_host());
    d.i32["id"] = fluid_.id.to_host();
  }
  std::vector<double> secs, calls;
  for (const StageTiming& s : timing_) secs.push_back(s.seconds), calls.push_back(double(s.calls));
  d.f64["stage_seconds"] = secs;
  d.f64["stage_calls"] = calls;
  // Per-particle arrays in the order of x: a piece's owned values, split by id, else local.
  const auto per_particle = [&](const auto& b) {
    return piece ? owned_values(b) : distributed() ? by_id(b) : b.to_host();
  };
  if (mag_) {
    d.f32["mag_m"] = flat(per_particle(mag_->m));
    d.f32["mag_H"] = flat(per_particle(mag_->H));
    if (distributed() ? held_mutual() && mag_->mutual_valid
                      : mag_->mutual.size() == size_t(fluid_.n))  // alike on every rank
      d.f32["mag_mutual"] = flat(per_particle(mag_->mutual));
    d.scalars["mag_solves"] = double(mag_->solves);
    d.scalars["mag_unconverged"] = double(mag_->unconverged);
    d.scalars["mag_total_iterations"] = double(mag_->total_iterations);
    d.scalars["mag_max_residual"] = mag_->max_residual;
    d.scalars["mag_steps_since_solve"] = mag_->steps_since_solve;
    d.scalars["mag_hext_norm_at_solve"] = mag_->hext_norm_at_solve;
    std::vector<double> st, it, res, conv;
    for (const SolveRecord& r : mag_->history) {
      st.push_back(double(r.step));
      it.push_back(r.iterations);
      res.push_back(r.residual);
      conv.push_back(r.converged);
    }
    d.f64["solve_step"] = st;
    d.f64["solve_iterations"] = it;
    d.f64["solve_residual"] = res;
    d.f64["solve_converged"] = conv;
  }
  if (dfsph_) {  // the warm start (bit-exact restore) and the solves' statistics
    d.f32["dfsph_kappa"] = per_particle(dfsph_->kappa);
    d.f32["dfsph_kappa_v"] = per_particle(dfsph_->kappa_v);
    for (const auto& [name, st] :
         {std::pair<const char*, const PressureSolveStats*>{"dfsph_density", &dfsph_->density},
          {"dfsph_divergence", &dfsph_->divergence}}) {
      const std::string k(name);
      d.f64[k + "_stats"] = {double(st->solves),      double(st->total_iterations),
                             double(st->unconverged), double(st->most_iterations),
                             st->sum_error,           st->max_error};
    }
  }
  if (seeds_) {  // seeds and their count rule's state
    const SeedHost h = seeds_to_host(*seeds_);
    d.scalars["seed_n"] = h.n();
    d.scalars["seed_next_id"] = seeds_->next_id;
    d.scalars["seed_next_update"] = seeds_->next_update;
    d.scalars["seed_placed"] = seeds_->placed;
    d.f32["seed_x"] = flat(h.x);
    d.f32["seed_v"] = flat(h.v);
    d.f32["seed_H"] = flat(h.H);
    d.f32["seed_normal"] = flat(h.normal);
    d.f32["seed_anchor"] = flat(h.anchor);
    d.f32["seed_w"] = h.w;
    d.f32["seed_rate"] = h.rate;
    d.f32["seed_Mrel"] = h.Mrel;
    d.f32["seed_rho"] = h.rho;
    d.i32["seed_id"] = h.id;
    std::vector<double> t, n, tg, a, sp, rt;
    for (const SeedState::Update& u : seeds_->history) {
      t.push_back(u.t), n.push_back(u.seeds), tg.push_back(u.target), a.push_back(u.area);
      sp.push_back(u.spawned), rt.push_back(u.retired);
    }
    d.f64["seed_upd_t"] = t;
    d.f64["seed_upd_n"] = n;
    d.f64["seed_upd_target"] = tg;
    d.f64["seed_upd_area"] = a;
    d.f64["seed_upd_spawned"] = sp;
    d.f64["seed_upd_retired"] = rt;
  }
  if (pattern_on_) {  // per frame: t, relief, tip count n, then x, y, z, height of each tip
    std::vector<double> f;
    for (const PatternFrame& p : pattern_frames_) {
      f.push_back(p.t), f.push_back(p.relief), f.push_back(double(p.tips.size()));
      for (const SpikeTip& k : p.tips) f.insert(f.end(), {k.x, k.y, k.z, k.height});
    }
    d.f64["pattern_frames"] = f;
    std::vector<double> w;
    for (const PatternFrame& p : pattern_frames_) w.push_back(p.wall);
    d.f64["pattern_walls"] = w;
  }
  return d;
}

void Simulation::restore(const CheckpointData& d) {
  const Backend b = exec_.backend;
  if (static_cast<long long>(d.scalar("fluid_n")) != n_global_)
    throw CheckpointError("checkpoint holds " + std::to_string(int(d.scalar("fluid_n"))) +
                          " fluid particles, the case creates " + std::to_string(n_global_));
  // A piece (checkpoint_piece, or pieces merged by merge_checkpoint_pieces) holds some of the
  // particles; across ranks each rank passes the pieces it read and the particles go to their
  // owners. On one rank a piece must hold them all (any order: a restored run keeps its order).
  const bool piece = d.scalars.count("piece_n") > 0;
  const long long held = piece ? static_cast<long long>(d.scalar("piece_n")) : n_global_;
  if (piece && distributed()) {
    const long long total = comm_->sum(held);
    if (total != n_global_)  // alike on every rank: all throw
      throw CheckpointError("the checkpoint's pieces hold " + std::to_string(total) +
                            " fluid particles, the case creates " + std::to_string(n_global_));
  } else if (held != n_global_) {
    throw CheckpointError("checkpoint piece holds " + std::to_string(held) + " of " +
                          std::to_string(n_global_) + " fluid particles");
  }
  const size_t n3 = 3 * size_t(held);
  auto id = d.i32.find("id");
  if (id == d.i32.end() || id->second.size() != size_t(held))
    throw CheckpointError("checkpoint array 'id' is missing or has the wrong size");
  if (distributed()) {  // any rank count's checkpoint: each rank keeps its cells' particles
    Carried all;
    all.id = id->second;
    all.vec = {unflat(need(d, "x", n3)), unflat(need(d, "v", n3))};
    if (mag_) {
      all.vec.push_back(unflat(need(d, "mag_m", n3)));
      all.vec.push_back(unflat(need(d, "mag_H", n3)));
    }
    if (held_mutual())  // carried (carried()); zeros, marked invalid, without it
      all.vec.push_back(d.f32.count("mag_mutual") ? unflat(need(d, "mag_mutual", n3))
                                                  : std::vector<Vec3>(size_t(held), Vec3{0, 0, 0}));
    if (dfsph_) {  // a checkpoint of another solver: a cold start
      const size_t n = size_t(held);
      const bool warm = d.f32.count("dfsph_kappa") > 0;
      all.sca.push_back(warm ? need(d, "dfsph_kappa", n) : std::vector<float>(n, 0.0f));
      all.sca.push_back(warm ? need(d, "dfsph_kappa_v", n) : std::vector<float>(n, 0.0f));
    }
    if (piece)
      send_to_owners(std::move(all));
    else
      keep_own(std::move(all));
  } else {
    fluid_.x.from_host(b, unflat(need(d, "x", n3)));
    fluid_.v.from_host(b, unflat(need(d, "v", n3)));
    fluid_.id.from_host(b, id->second);
  }
  whole_.step = -1;  // the gathered copy is of another state
  t_ = d.scalar("t");
  dt_ = d.scalar("dt");
  steps_ = static_cast<long long>(d.scalar("steps"));
  for (int b = 0; b < kDtBounds; ++b)  // older checkpoints: not counted
    bound_steps_[b] =
        static_cast<long long>(d.scalar_or(std::string("dt_bound_steps_") + dt_bound_name(b), 0));
  dt_scale_ = d.scalar("dt_scale");
  auto secs = d.f64.find("stage_seconds"), calls = d.f64.find("stage_calls");
  if (secs != d.f64.end() && calls != d.f64.end() && secs->second.size() == timing_.size())
    for (size_t k = 0; k < timing_.size(); ++k) {
      timing_[k].seconds = secs->second[k];
      timing_[k].calls = static_cast<long long>(calls->second[k]);
    }
  if (mag_) {
    if (!distributed()) {  // split: keep_own placed them
      mag_->m.from_host(b, unflat(need(d, "mag_m", n3)));
      mag_->H.from_host(b, unflat(need(d, "mag_H", n3)));
    }
    const bool mutual = d.f32.count("mag_mutual") > 0;
    if (distributed()) {
      mag_->mutual_valid = mutual && held_mutual();  // keep_own placed it
    } else if (mutual) {
      mag_->mutual.from_host(b, unflat(need(d, "mag_mutual", n3)));
      mag_->mutual_valid = true;
    } else {
      mag_->mutual.release();
      mag_->mutual_valid = false;
    }
    mag_->solves = static_cast<long long>(d.scalar("mag_solves"));
    mag_->unconverged = static_cast<long long>(d.scalar("mag_unconverged"));
    mag_->total_iterations = static_cast<long long>(d.scalar("mag_total_iterations"));
    mag_->max_residual = d.scalar("mag_max_residual");
    mag_->steps_since_solve = static_cast<int>(d.scalar("mag_steps_since_solve"));
    mag_->hext_norm_at_solve = d.scalar_or("mag_hext_norm_at_solve", 0.0);  // older: unscaled
    mag_->history.clear();
    const auto& st = d.f64.at("solve_step");
    const auto& it = d.f64.at("solve_iterations");
    const auto& res = d.f64.at("solve_residual");
    const auto& conv = d.f64.at("solve_converged");
    for (size_t k = 0; k < st.size(); ++k)
      mag_->history.push_back(
          {static_cast<long long>(st[k]), static_cast<int>(it[k]), res[k], conv[k] != 0});
    mag_->now = mag_->system.at(t_);
    move_bodies(t_);
  }
  if (dfsph_) {  // a checkpoint of another solver restores with a cold start
    const size_t n = size_t(fluid_.n);
    if (!distributed()) {  // split: keep_own placed them
      if (d.f32.count("dfsph_kappa")) {
        dfsph_->kappa.from_host(b, need(d, "dfsph_kappa", n));
        dfsph_->kappa_v.from_host(b, need(d, "dfsph_kappa_v", n));
      } else {
        dfsph_->kappa.zero();
        dfsph_->kappa_v.zero();
      }
    }
    for (auto [name, st] :
         {std::pair<const char*, PressureSolveStats*>{"dfsph_density_stats", &dfsph_->density},
          {"dfsph_divergence_stats", &dfsph_->divergence}}) {
      auto it = d.f64.find(name);
      *st = PressureSolveStats{};
      if (it == d.f64.end() || it->second.size() != 6) continue;
      const std::vector<double>& v = it->second;
      st->solves = static_cast<long long>(v[0]);
      st->total_iterations = static_cast<long long>(v[1]);
      st->unconverged = static_cast<long long>(v[2]);
      st->most_iterations = static_cast<int>(v[3]);
      st->sum_error = v[4];
      st->max_error = v[5];
    }
  }
  if (seeds_) {
    const size_t k = size_t(d.scalar("seed_n"));
    SeedHost h;
    h.x = unflat(need(d, "seed_x", 3 * k));
    h.v = unflat(need(d, "seed_v", 3 * k));
    h.H = unflat(need(d, "seed_H", 3 * k));
    h.normal = unflat(need(d, "seed_normal", 3 * k));
    h.anchor = unflat(need(d, "seed_anchor", 3 * k));
    h.w = need(d, "seed_w", k);
    h.rate = need(d, "seed_rate", k);
    h.Mrel = need(d, "seed_Mrel", k);
    h.rho = need(d, "seed_rho", k);
    auto sid = d.i32.find("seed_id");
    if (sid == d.i32.end() || sid->second.size() != k)
      throw CheckpointError("checkpoint array 'seed_id' is missing or has the wrong size");
    h.id = sid->second;
    if (h.n() > seeds_->capacity)
      throw CheckpointError(
          "checkpoint holds " + std::to_string(h.n()) +
          " seeds, more than spikes.max_seeds = " + std::to_string(seeds_->capacity));
    seeds_from_host(*seeds_, b, h);
    seeds_->next_id = int(d.scalar("seed_next_id"));
    seeds_->next_update = d.scalar("seed_next_update");
    seeds_->placed = d.scalar("seed_placed") != 0;
    seeds_->history.clear();
    const auto& t = d.f64.at("seed_upd_t");
    for (size_t q = 0; q < t.size(); ++q)
      seeds_->history.push_back({t[q], int(d.f64.at("seed_upd_n")[q]),
                                 d.f64.at("seed_upd_target")[q], d.f64.at("seed_upd_area")[q],
                                 int(d.f64.at("seed_upd_spawned")[q]),
                                 int(d.f64.at("seed_upd_retired")[q])});
  }
  if (pattern_on_) {
    pattern_frames_.clear();
    auto it = d.f64.find("pattern_frames");
    const std::vector<double> none;
    const std::vector<double>& f = it == d.f64.end() ? none : it->second;
    for (size_t q = 0; q + 3 <= f.size();) {
      PatternFrame p;
      p.t = f[q];
      p.relief = f[q + 1];
      const size_t n = size_t(f[q + 2]);
      q += 3;
      if (q + 4 * n > f.size())
        throw CheckpointError("checkpoint array 'pattern_frames' is cut short");
      for (size_t k = 0; k < n; ++k, q += 4) p.tips.push_back({f[q], f[q + 1], f[q + 2], f[q + 3]});
      p.stats = pattern_stats(p.tips, pattern_finder_, pattern_margin_);
      pattern_frames_.push_back(std::move(p));
    }
    auto w = d.f64.find("pattern_walls");  // older checkpoints: none
    if (w != d.f64.end() && w->second.size() == pattern_frames_.size())
      for (size_t q = 0; q < w->second.size(); ++q) pattern_frames_[q].wall = w->second[q];
  }
}

namespace {
// The per-particle arrays of a checkpoint (in the order of x), as pieces split them.
const char* const kParticleF32[] = {"x",          "v",           "mag_m",        "mag_H",
                                    "mag_mutual", "dfsph_kappa", "dfsph_kappa_v"};
}  // namespace

CheckpointData merge_checkpoint_pieces(std::vector<CheckpointData> parts) {
  if (parts.empty()) throw CheckpointError("no checkpoint pieces to merge");
  CheckpointData out = std::move(parts[0]);
  double n = out.scalar("piece_n");
  for (size_t k = 1; k < parts.size(); ++k) {
    CheckpointData& p = parts[k];
    for (const char* a : kParticleF32) {
      auto to = out.f32.find(a);
      if (to == out.f32.end()) continue;
      auto from = p.f32.find(a);
      if (from == p.f32.end())
        throw CheckpointError(std::string("checkpoint piece lacks array '") + a + "'");
      to->second.insert(to->second.end(), from->second.begin(), from->second.end());
    }
    auto from = p.i32.find("id");
    if (from == p.i32.end()) throw CheckpointError("checkpoint piece lacks array 'id'");
    std::vector<int32_t>& id = out.i32["id"];
    id.insert(id.end(), from->second.begin(), from->second.end());
    n += p.scalar("piece_n");
  }
  out.scalars["piece_n"] = n;
  return out;
}

CheckpointData checkpoint_without_particles(CheckpointData d) {
  for (const char* a : kParticleF32) {
    auto it = d.f32.find(a);
    if (it != d.f32.end()) it->second.clear();
  }
  d.i32["id"].clear();
  d.scalars["piece_n"] = 0;
  return d;
}

}  // namespace ferro
