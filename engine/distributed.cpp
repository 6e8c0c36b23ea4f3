// The fluid across ranks (issue 19; engine/domain.h): each rank steps the particles in its
// run of the Morton curve ("owned") plus copies of every particle within two supports of them
// ("ghosts"). Every step starts with the exchange: owned particles that crossed into another
// rank's cells move there, the split is rebalanced when a rank holds 10% more than its share,
// and the ghosts are sent afresh. Ghosts reach two supports (the cells around each owned
// particle's cell, each cell two supports wide), so what an owned particle reads from a
// neighbour one support away is computed right on its own rank: that neighbour's density, and
// a wall sample's wetness (a sum over the fluid within a support of the sample, read by the
// ambient-pressure term). One quantity reads further: a ghost's Akinci normal sums its
// neighbours' densities, up to three supports from the owned particle, beyond the 27 cells
// where the particle sits near a face of its cell; with surface tension, the ghosts therefore
// take their owners' densities before the normals (HaloRefresh_Density); likewise DFSPH's
// ghosts take their owners' residuals and velocities in every solve iteration, and the
// magnetization's ghosts their owners' K m. The scenes of tests/mpi_split.cpp span few cells,
// so there nearly every particle is a ghost on every rank and these refreshes change nothing
// measurable: they close the case of a wide scene, where the 27 cells end two supports out.
// The exchange runs on the host (the particles' x, v and id cross the bus once a step on a
// GPU); ghosts are refreshed through the host too. Output, checkpoints and the surface use the
// whole fluid, gathered (Simulation::by_id), so the files are those of one rank.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "engine/neighbor_search.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"

namespace ferro {

namespace {
template <class T>
std::vector<T> unpack(const std::vector<char>& in) {
  std::vector<T> out(in.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), in.data(), out.size() * sizeof(T));
  return out;
}

// Particles as they cross to another rank: id, then each carried Vec3 array's value (x, v,
// and the magnetization's warm start m and field H with magnets), then each carried scalar's
// (DFSPH's warm starts kappa and kappa_v).
struct Packed : Simulation::Carried {
  Packed(size_t nv, size_t ns) {
    vec.resize(nv);
    sca.resize(ns);
  }
  explicit Packed(Simulation::Carried c) : Simulation::Carried(std::move(c)) {}
  size_t size() const { return id.size(); }
  size_t record() const {
    return sizeof(int32_t) + vec.size() * sizeof(Vec3) + sca.size() * sizeof(float);
  }
  void push(const Packed& from, size_t i) {
    id.push_back(from.id[i]);
    for (size_t a = 0; a < vec.size(); ++a) vec[a].push_back(from.vec[a][i]);
    for (size_t a = 0; a < sca.size(); ++a) sca[a].push_back(from.sca[a][i]);
  }
  void write(std::vector<char>& out, size_t i) const {
    const size_t at = out.size();
    out.resize(at + record());
    char* p = out.data() + at;
    std::memcpy(p, &id[i], sizeof(int32_t));
    p += sizeof(int32_t);
    for (size_t a = 0; a < vec.size(); ++a, p += sizeof(Vec3))
      std::memcpy(p, &vec[a][i], sizeof(Vec3));
    for (size_t a = 0; a < sca.size(); ++a, p += sizeof(float))
      std::memcpy(p, &sca[a][i], sizeof(float));
  }
  void read(const std::vector<char>& in) {
    const size_t rec = record();
    for (size_t at = 0; at + rec <= in.size(); at += rec) {
      const char* p = in.data() + at;
      int32_t k;
      std::memcpy(&k, p, sizeof k);
      id.push_back(k);
      p += sizeof(int32_t);
      for (size_t a = 0; a < vec.size(); ++a, p += sizeof(Vec3)) {
        Vec3 v;
        std::memcpy(&v, p, sizeof v);
        vec[a].push_back(v);
      }
      for (size_t a = 0; a < sca.size(); ++a, p += sizeof(float)) {
        float v;
        std::memcpy(&v, p, sizeof v);
        sca[a].push_back(v);
      }
    }
  }
};
}  // namespace

std::vector<Buffer<Vec3>*> Simulation::carried() {
  std::vector<Buffer<Vec3>*> c{&fluid_.x, &fluid_.v};
  if (mag_) c.insert(c.end(), {&mag_->m, &mag_->H});
  if (held_mutual()) c.push_back(&mag_->mutual);  // held solves: the solve's mutual part
  return c;
}

std::vector<Buffer<float>*> Simulation::carried_scalars() {
  if (dfsph_) return {&dfsph_->kappa, &dfsph_->kappa_v};
  return {};
}

Simulation::Carried Simulation::carried_host() {
  Carried c;
  c.id = fluid_.id.to_host();
  for (Buffer<Vec3>* b : carried()) {
    c.vec.push_back(b->to_host());
    // Before the first solve (and after a restore) the held part is not there yet: zeros,
    // marked invalid (mutual_valid) until the next whole force.
    if (c.vec.back().size() != c.id.size()) c.vec.back().assign(c.id.size(), Vec3{0, 0, 0});
  }
  for (Buffer<float>* b : carried_scalars()) c.sca.push_back(b->to_host());
  return c;
}

std::string Simulation::distributed_unsupported(const Case& c) const {
  if (params_.magnetics && params_.mag.solver == MagSolver::GaussSeidel)
    return "magnetics.solver = \"gauss-seidel\" (a sequential sweep)";
  if (params_.spikes && c.spikes.method == "physical") return "spikes.method = \"physical\"";
  return "";
}

void Simulation::init_split() {
  char mine[128] = {};
  std::snprintf(mine, sizeof mine, "%s", device_name(exec_.backend).c_str());
  const std::vector<char> all = comm_->allgatherv(mine, sizeof mine);
  for (size_t at = 0; at + sizeof mine <= all.size(); at += sizeof mine)
    rank_devices_.emplace_back(all.data() + at);
  const GridParams& g = fluid_.grid.params;
  const float cell = 1.0f / g.inv_cell;
  const Vec3 hi = g.origin + make_vec3(g.nx * cell, g.ny * cell, g.nz * cell);
  part_.init(g.origin, hi, 2.0f * params_.kernel.H, comm_->size());
}

// Every rank has the whole fluid (the same particles in the same order: the case's sample or
// a checkpoint): each keeps the particles of its cells after a balance on all of them (no
// messages needed). all: the carried arrays (carried(), carried_scalars()) and the ids.
void Simulation::keep_own(Carried all_in) {
  Packed all(std::move(all_in)), mine(all.vec.size(), all.sca.size());
  std::vector<long long> count(size_t(part_.cells()), 0);
  for (const Vec3& p : all.vec[0]) ++count[size_t(part_.cell_of(p))];
  balanced_fullest_ = part_.balance(count, comm_->size());
  ++rebalances_;
  for (size_t i = 0; i < all.size(); ++i)
    if (part_.owner(all.vec[0][i]) == comm_->rank()) mine.push(all, i);
  n_global_ = static_cast<long long>(all.size());
  take_owned(mine);
}

// After a restore: `mine` are this rank's owned particles, no ghosts yet (the next step's
// exchange sends them).
void Simulation::take_owned(const Carried& mine) {
  set_local(mine, int(mine.id.size()));
  if (mag_) mag_->mutual_valid = false;  // carried as zeros until the next whole force
  for (auto* s : {&send_old_, &send_slot_, &recv_slot_}) s->assign(size_t(comm_->size()), {});
  recv_first_.assign(size_t(comm_->size()), 0);
}

// Each rank holds some of the particles (the checkpoint pieces it read, any number): a balance
// on every rank's counts (the partition keep_own makes of the whole), then each particle goes
// to its owner. No rank holds the whole fluid.
void Simulation::send_to_owners(Carried given_in) {
  const Comm& C = *comm_;
  const int R = C.size(), me = C.rank();
  Packed given(std::move(given_in)), keep(given.vec.size(), given.sca.size());
  std::vector<long long> count(size_t(part_.cells()), 0);
  for (const Vec3& p : given.vec[0]) ++count[size_t(part_.cell_of(p))];
  C.sum_in_place(count);
  balanced_fullest_ = part_.balance(count, R);
  ++rebalances_;
  std::vector<std::vector<char>> send(static_cast<size_t>(R));
  for (size_t i = 0; i < given.size(); ++i) {
    const int to = part_.owner(given.vec[0][i]);
    if (to == me)
      keep.push(given, i);
    else
      given.write(send[size_t(to)], i);
  }
  for (const std::vector<char>& in : C.alltoallv(send)) keep.read(in);
  take_owned(keep);
}

// The local arrays: the carried arrays and ids of `owned` owned particles followed by ghosts;
// the per-particle buffers the stages fill are sized to match (rewritten every step).
void Simulation::set_local(const Carried& p, int owned) {
  const Backend b = exec_.backend;
  FluidState& f = fluid_;
  f.n = int(p.id.size());
  n_owned_ = owned;
  far_x_of_ = nullptr;  // the gathered positions are of the last arrangement
  const std::vector<Buffer<Vec3>*> c = carried();
  for (size_t a = 0; a < c.size(); ++a) c[a]->from_host(b, p.vec[a]);
  const std::vector<Buffer<float>*> cs = carried_scalars();
  for (size_t a = 0; a < cs.size(); ++a) cs[a]->from_host(b, p.sca[a]);
  f.id.from_host(b, p.id);
  std::vector<float> mask(p.id.size(), 0.0f);
  std::fill(mask.begin(), mask.begin() + owned, 1.0f);
  owned_.from_host(b, mask);
  const size_t n = size_t(f.n);
  for (Buffer<float>* q : {&f.rho, &f.p, &f.scratch1, &f.scratch2, &scratch3_}) q->reset(b, n);
  f.a.reset(b, n);
  f.tmp3.reset(b, n);
  f.tmpi.reset(b, n);
  if (params_.surface_tension) f.normal.reset(b, n);
  if (mag_) {
    mag_->force.reset(b, n);
    mag_->force.zero();
    if (!held_mutual()) mag_->mutual.release();  // else carried, as set above
  }
  if (dfsph_) dfsph_->alpha.reset(b, n);
}

void Simulation::exchange_particles() {
  const Comm& C = *comm_;
  const int R = C.size(), me = C.rank();
  FluidState& f = fluid_;
  const Packed here(carried_host());
  const std::vector<Vec3>& x = here.vec[0];
  const std::vector<float> own = owned_.to_host();
  std::vector<int> mine;
  for (int i = 0; i < f.n; ++i)
    if (own[i] > 0.5f) mine.push_back(i);
  // Rebalance when the fullest rank holds 10% more than its share, or than the last balance
  // gave it (cells two supports wide can split a small scene only so finely).
  const double fullest = C.max(double(mine.size()));
  if (fullest > 1.1 * std::max(double(n_global_) / R, double(balanced_fullest_))) {
    std::vector<long long> count(size_t(part_.cells()), 0);
    for (int i : mine) ++count[size_t(part_.cell_of(x[i]))];
    C.sum_in_place(count);
    balanced_fullest_ = part_.balance(count, R);
    ++rebalances_;
  }
  // Owned particles now in another rank's cells go there.
  std::vector<std::vector<char>> send(static_cast<size_t>(R));
  Packed keep(here.vec.size(), here.sca.size());
  for (int i : mine) {
    const int to = part_.owner(x[i]);
    if (to == me)
      keep.push(here, size_t(i));
    else
      here.write(send[size_t(to)], size_t(i)), ++migrated_;
  }
  for (const std::vector<char>& in : C.alltoallv(send)) keep.read(in);
  // Ghosts: each owned particle to the other owners of the cells around it.
  std::vector<std::vector<char>> gsend(static_cast<size_t>(R));
  for (auto& s : send_old_) s.clear();
  std::vector<int> to;
  for (size_t k = 0; k < keep.size(); ++k) {
    part_.ghost_ranks(keep.vec[0][k], me, to);
    for (int r : to) {
      keep.write(gsend[size_t(r)], k);
      send_old_[size_t(r)].push_back(int(k));
    }
  }
  const std::vector<std::vector<char>> grecv = C.alltoallv(gsend);
  const int owned = int(keep.size());
  for (int r = 0; r < R; ++r) {
    recv_first_[size_t(r)] = int(keep.size());
    keep.read(grecv[size_t(r)]);
  }
  ghosts_sum_ += static_cast<long long>(keep.size()) - owned;
  ++exchanges_;
  set_local(keep, owned);
}

// After the neighbour sort moved every particle (old index perm[i] to i): where the ghosts
// this rank sends and receives now sit, and the owned mask in the new order.
void Simulation::remap_halo() {
  FluidState& f = fluid_;
  const std::vector<uint32_t> perm = f.grid.perm.to_host();
  std::vector<int> new_of_old(perm.size());
  for (size_t i = 0; i < perm.size(); ++i) new_of_old[perm[i]] = int(i);
  for (size_t r = 0; r < send_old_.size(); ++r) {
    send_slot_[r].resize(send_old_[r].size());
    for (size_t k = 0; k < send_old_[r].size(); ++k)
      send_slot_[r][k] = new_of_old[size_t(send_old_[r][k])];
  }
  for (size_t r = 0; r < recv_slot_.size(); ++r) {
    const int first = recv_first_[r];
    const int last = r + 1 < recv_first_.size() ? recv_first_[r + 1] : f.n;
    recv_slot_[r].resize(size_t(last - first));
    for (int k = first; k < last; ++k) recv_slot_[r][size_t(k - first)] = new_of_old[size_t(k)];
  }
  far_x_of_ = nullptr;  // the particles moved in the local arrays
  if (f.n == 0) return;
  gather(exec_, f.grid.perm.data(), owned_.data(), f.scratch1.data(), f.n);
  owned_.swap(f.scratch1);
}

template <class T>
void Simulation::sync_ghosts_impl(T* data) {
  const bool host = exec_.backend == Backend::Cpu;
  const size_t n = size_t(fluid_.n);
  std::vector<T> copy;
  if (!host) {
    copy.resize(n);
    if (n) mem::to_host(copy.data(), data, n * sizeof(T), exec_.backend);
  }
  T* d = host ? data : copy.data();
  std::vector<std::vector<char>> send(send_slot_.size());
  for (size_t r = 0; r < send_slot_.size(); ++r) {
    send[r].resize(send_slot_[r].size() * sizeof(T));
    T* out = reinterpret_cast<T*>(send[r].data());
    for (size_t k = 0; k < send_slot_[r].size(); ++k) out[k] = d[send_slot_[r][k]];
  }
  const std::vector<std::vector<char>> recv = comm_->alltoallv(send);
  for (size_t r = 0; r < recv.size(); ++r) {
    if (recv[r].size() != recv_slot_[r].size() * sizeof(T))
      throw std::logic_error("ghost refresh: a rank sent an unexpected count");
    const std::vector<T> in = unpack<T>(recv[r]);
    for (size_t k = 0; k < in.size(); ++k) d[recv_slot_[r][k]] = in[k];
  }
  if (!host && n) mem::from_host(data, copy.data(), n * sizeof(T), exec_.backend);
}

void Simulation::sync_ghosts(Buffer<float>& b) { sync_ghosts_impl(b.data()); }
void Simulation::sync_ghosts(Buffer<Vec3>& b) { sync_ghosts_impl(b.data()); }

// The far field (or force) at the n local particles from every rank's owned dipoles, by direct
// summation (a locally essential tree is the scalable successor): each rank's owned moments
// gathered (and its positions, once per arrangement of the local particles: far_x_ stays valid
// until set_local or the sort moves them), every rank's local particles swept against all.
void Simulation::far_dipoles(const Vec3* x, const Vec3* m, int n, Vec3* out, bool force) {
  if (let_) {
    far_tree(x, m, n, out, force);
    return;
  }
  const Backend b = exec_.backend;
  const auto gather_owned = [&](const Vec3* v, Buffer<Vec3>& to) {
    const std::vector<Vec3> mine = owned_values(v, static_cast<size_t>(n));
    to.from_host(b, unpack<Vec3>(comm_->allgatherv(mine.data(), mine.size() * sizeof(Vec3))));
  };
  if (far_x_of_ != x) {
    gather_owned(x, far_x_);
    far_x_of_ = x;
  }
  gather_owned(m, far_m_);
  if (n == 0) return;
  const int ns = int(far_m_.size());
  if (force)
    mag_force_from(exec_, x, m, n, far_x_.data(), far_m_.data(), ns, out);
  else
    mag_field_from(exec_, x, n, far_x_.data(), far_m_.data(), ns, out);
}

// The owned particles' far field (or force) from the locally essential trees; a ghost takes
// its owner's, as the direct sum above gives it (the same position and moment). The positions
// go to the trees once per arrangement of the local particles, as far_x_ above.
void Simulation::far_tree(const Vec3* x, const Vec3* m, int n, Vec3* out, bool force) {
  const Backend b = exec_.backend;
  const auto owned_of = [&](const Vec3* v, Buffer<Vec3>& to) {
    std::vector<Vec3> h(static_cast<size_t>(n)), mine(let_idx_.size());
    if (n > 0) mem::to_host(h.data(), v, h.size() * sizeof(Vec3), b);
    for (size_t k = 0; k < let_idx_.size(); ++k) mine[k] = h[size_t(let_idx_[k])];
    to.from_host(b, mine);
  };
  if (far_x_of_ != x) {
    const std::vector<float> own = owned_host();
    let_idx_.clear();
    for (int i = 0; i < n; ++i)
      if (own[size_t(i)] > 0.5f) let_idx_.push_back(i);
    owned_of(x, let_x_);
    let_->prepare(exec_, let_x_.data(), static_cast<int>(let_idx_.size()));
    far_x_of_ = x;
  }
  owned_of(m, let_m_);
  let_out_.reset(b, let_idx_.size());
  let_->apply(exec_, let_m_.data(), let_out_.data(), force);
  if (n > 0) {
    const std::vector<Vec3> mine = let_out_.to_host();
    std::vector<Vec3> h(static_cast<size_t>(n), Vec3{0, 0, 0});
    for (size_t k = 0; k < let_idx_.size(); ++k) h[size_t(let_idx_[k])] = mine[k];
    mem::from_host(out, h.data(), h.size() * sizeof(Vec3), b);
  }
  // apply_K refreshes the ghosts after its near field; the force is not refreshed there.
  if (force) sync_ghosts_impl(out);
}

void Simulation::split_magnetics() {
  // "auto" resolves on each rank's backend: ranks of mixed backends must still agree (their
  // collectives differ), so the tree if any rank chose it.
  if (comm_->max(split_field_method_ == "tree" ? 1 : 0) > 0)
    let_ = std::make_unique<DipoleField_LocallyEssentialTree>(*comm_, params_.mag.theta);
  MagnetizationSolver::Split sp;
  sp.mask = [this] { return static_cast<const float*>(owned_.data()); };
  sp.sum = [this](double v) { return comm_->sum(v); };
  sp.max = [this](double v) { return comm_->max(v); };
  sp.sync = [this](Vec3* d) { sync_ghosts_impl(d); };
  sp.far = [this](const Vec3* x, const Vec3* m, int n, Vec3* out, bool force) {
    far_dipoles(x, m, n, out, force);
  };
  mag_->solver.set_split(std::move(sp));
}

std::pair<double, int> Simulation::global_worst(double value, int id) const {
  struct Pick {
    double v;
    int id;
  } mine{value, id};
  const std::vector<Pick> all = unpack<Pick>(comm_->allgatherv(&mine, sizeof mine));
  Pick best = all.empty() ? mine : all[0];
  for (const Pick& p : all)
    if (p.v > best.v) best = p;
  return {best.v, best.id};
}

// This rank's owned values of b, in its local order (a piece of the whole fluid).
template <class T>
std::vector<T> Simulation::owned_values(const Buffer<T>& b) const {
  return owned_values(b.data(), b.size());
}
template <class T>
std::vector<T> Simulation::owned_values(const T* v, size_t n) const {
  std::vector<T> h(n);
  if (n) mem::to_host(h.data(), v, n * sizeof(T), exec_.backend);
  const std::vector<float> own = owned_host();
  std::vector<T> out;
  for (size_t i = 0; i < h.size(); ++i)
    if (own.empty() || own[i] > 0.5f) out.push_back(h[i]);
  return out;
}
template std::vector<Vec3> Simulation::owned_values(const Buffer<Vec3>&) const;
template std::vector<float> Simulation::owned_values(const Buffer<float>&) const;
template std::vector<int32_t> Simulation::owned_values(const Buffer<int32_t>&) const;

// Every rank's owned values of b, placed by particle id (size: the whole fluid).
template <class T>
std::vector<T> Simulation::gathered_by_id(const Buffer<T>& b) const {
  const std::vector<T> h = owned_values(b);
  const std::vector<int32_t> id = owned_values(fluid_.id);
  struct Item {
    int32_t id;
    T v;
  };
  std::vector<Item> mine;
  for (size_t i = 0; i < h.size(); ++i) mine.push_back({id[i], h[i]});
  const std::vector<Item> all =
      unpack<Item>(comm_->allgatherv(mine.data(), mine.size() * sizeof(Item)));
  if (static_cast<long long>(all.size()) != n_global_)
    throw std::logic_error("gather: the ranks hold " + std::to_string(all.size()) +
                           " particles, not " + std::to_string(n_global_));
  std::vector<T> out(all.size());
  for (const Item& it : all) out[size_t(it.id)] = it.v;
  return out;
}
template std::vector<Vec3> Simulation::gathered_by_id(const Buffer<Vec3>&) const;
template std::vector<float> Simulation::gathered_by_id(const Buffer<float>&) const;

const Simulation::WholeFluid& Simulation::whole_fluid() const {
  WholeFluid& w = whole_;
  if (w.step == steps_ && w.t == t_) return w;
  const std::vector<Vec3> x = gathered_by_id(fluid_.x), v = gathered_by_id(fluid_.v);
  const std::vector<float> rho = gathered_by_id(fluid_.rho);
  const std::vector<Vec3> H = mag_ ? gathered_by_id(mag_->H) : std::vector<Vec3>{};
  const std::vector<Vec3> m = mag_ ? gathered_by_id(mag_->m) : std::vector<Vec3>{};
  w.step = steps_;
  w.t = t_;
  w.n = comm_->root() ? int(x.size()) : 0;
  if (!comm_->root()) return w;
  const Backend b = exec_.backend;
  const int n = w.n;
  Buffer<Vec3> raw;
  raw.from_host(b, x);
  w.grid.params = fluid_.grid.params;
  sort_by_cell(exec_, w.grid, raw.data(), n);
  auto sorted = [&](Buffer<Vec3>& out, const std::vector<Vec3>& h) {
    Buffer<Vec3> in;
    in.from_host(b, h);
    out.reset(b, size_t(n));
    if (n > 0) gather(exec_, w.grid.perm.data(), in.data(), out.data(), n);
  };
  sorted(w.x, x);
  sorted(w.v, v);
  if (mag_) {
    sorted(w.H, H);
    sorted(w.m, m);
  }
  Buffer<float> in_rho;
  in_rho.from_host(b, rho);
  w.rho.reset(b, size_t(n));
  if (n > 0) gather(exec_, w.grid.perm.data(), in_rho.data(), w.rho.data(), n);
  return w;
}

// The free surface of the whole fluid, reconstructed on rank 0.
SurfaceMesh Simulation::distributed_surface_mesh(float cube, float iso) const {
  const WholeFluid& w = whole_fluid();
  if (!comm_->root()) return {};
  SurfaceOptions o = surface_;
  o.cube = cube;
  o.iso = iso;
  return reconstruct_surface(exec_, w.view(), w.x.data(), w.rho.data(), w.n, params_.mass,
                             params_.kernel, o);
}

void stage_domain_exchange(Simulation& sim) { sim.exchange_particles(); }
void stage_halo_density(Simulation& sim) {
  sim.sync_ghosts(sim.fluid().rho);
  sim.sync_ghosts(sim.fluid().p);
}

}  // namespace ferro
