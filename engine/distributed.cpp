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
// take their owners' densities before the normals (HaloRefresh_Density). On the dam break
// and the droplet (tests/mpi_split.cpp) the refresh changes nothing measurable: the rare case
// it closes did not occur there.
// The exchange runs on the host (the particles' x, v and id cross the bus once a step on a
// GPU); ghosts are refreshed through the host too. Output, checkpoints and the surface use the
// whole fluid, gathered (Simulation::by_id), so the files are those of one rank.
#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "engine/neighbor_search.h"
#include "engine/simulation.h"
#include "engine/stages/stages.h"

namespace ferro {

namespace {
struct Rec {  // a particle as it crosses to another rank
  Vec3 x, v;
  int32_t id;
};
template <class T>
void append(std::vector<char>& out, const T& v) {
  const char* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
template <class T>
std::vector<T> unpack(const std::vector<char>& in) {
  std::vector<T> out(in.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), in.data(), out.size() * sizeof(T));
  return out;
}
}  // namespace

std::string Simulation::distributed_unsupported(const Case& c) const {
  if (params_.magnetics) return "[[magnet]] (the magnetization solve and the Kelvin force)";
  if (params_.spikes) return "[spikes]";
  if (dfsph_) return "sph.solver = \"dfsph\"";
  if (c.surface.enabled && c.output.mesh != "none") return "output.mesh";
  return "";
}

void Simulation::init_split() {
  const GridParams& g = fluid_.grid.params;
  const float cell = 1.0f / g.inv_cell;
  const Vec3 hi = g.origin + make_vec3(g.nx * cell, g.ny * cell, g.nz * cell);
  part_.init(g.origin, hi, 2.0f * params_.kernel.H, comm_->size());
}

// Every rank has sampled the whole fluid (the same particles in the same order): each keeps
// the particles of its cells after a balance on all of them (no messages needed).
void Simulation::keep_own(std::vector<Vec3> x, std::vector<Vec3> v, std::vector<int32_t> id) {
  std::vector<long long> count(size_t(part_.cells()), 0);
  for (const Vec3& p : x) ++count[size_t(part_.cell_of(p))];
  balanced_fullest_ = part_.balance(count, comm_->size());
  ++rebalances_;
  std::vector<Vec3> ox, ov;
  std::vector<int32_t> oid;
  for (size_t i = 0; i < x.size(); ++i)
    if (part_.owner(x[i]) == comm_->rank()) {
      ox.push_back(x[i]);
      ov.push_back(v[i]);
      oid.push_back(id[i]);
    }
  n_global_ = static_cast<long long>(x.size());
  set_local(ox, ov, oid, int(ox.size()));
  for (auto* s : {&send_old_, &send_slot_, &recv_slot_}) s->assign(size_t(comm_->size()), {});
  recv_first_.assign(size_t(comm_->size()), 0);
}

// The local arrays: x, v, id of `owned` owned particles followed by ghosts; the per-particle
// buffers the stages fill are sized to match (their contents are rewritten every step).
void Simulation::set_local(const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                           const std::vector<int32_t>& id, int owned) {
  const Backend b = exec_.backend;
  FluidState& f = fluid_;
  f.n = int(x.size());
  n_owned_ = owned;
  f.x.from_host(b, x);
  f.v.from_host(b, v);
  f.id.from_host(b, id);
  std::vector<float> mask(x.size(), 0.0f);
  std::fill(mask.begin(), mask.begin() + owned, 1.0f);
  owned_.from_host(b, mask);
  const size_t n = size_t(f.n);
  for (Buffer<float>* q : {&f.rho, &f.p, &f.scratch1, &f.scratch2, &scratch3_}) q->reset(b, n);
  f.a.reset(b, n);
  f.tmp3.reset(b, n);
  f.tmpi.reset(b, n);
  if (params_.surface_tension) f.normal.reset(b, n);
}

void Simulation::exchange_particles() {
  const Comm& C = *comm_;
  const int R = C.size(), me = C.rank();
  FluidState& f = fluid_;
  const std::vector<Vec3> x = f.x.to_host(), v = f.v.to_host();
  const std::vector<int32_t> id = f.id.to_host();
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
  std::vector<Rec> keep;
  keep.reserve(mine.size());
  for (int i : mine) {
    const Rec r{x[i], v[i], id[i]};
    const int to = part_.owner(x[i]);
    if (to == me)
      keep.push_back(r);
    else
      append(send[size_t(to)], r), ++migrated_;
  }
  for (const std::vector<char>& in : C.alltoallv(send))
    for (const Rec& r : unpack<Rec>(in)) keep.push_back(r);
  // Ghosts: each owned particle to the other owners of the cells around it.
  std::vector<std::vector<char>> gsend(static_cast<size_t>(R));
  for (auto& s : send_old_) s.clear();
  std::vector<int> to;
  for (size_t k = 0; k < keep.size(); ++k) {
    part_.ghost_ranks(keep[k].x, me, to);
    for (int r : to) {
      append(gsend[size_t(r)], keep[k]);
      send_old_[size_t(r)].push_back(int(k));
    }
  }
  const std::vector<std::vector<char>> grecv = C.alltoallv(gsend);
  std::vector<Vec3> nx, nv;
  std::vector<int32_t> nid;
  for (const Rec& r : keep) nx.push_back(r.x), nv.push_back(r.v), nid.push_back(r.id);
  long long ghosts = 0;
  for (int r = 0; r < R; ++r) {
    recv_first_[size_t(r)] = int(nx.size());
    for (const Rec& g : unpack<Rec>(grecv[size_t(r)]))
      nx.push_back(g.x), nv.push_back(g.v), nid.push_back(g.id), ++ghosts;
  }
  ghosts_sum_ += ghosts;
  ++exchanges_;
  set_local(nx, nv, nid, int(keep.size()));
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
  if (f.n == 0) return;
  gather(exec_, f.grid.perm.data(), owned_.data(), f.scratch1.data(), f.n);
  owned_.swap(f.scratch1);
}

template <class T>
void Simulation::sync_ghosts_impl(Buffer<T>& b) {
  const bool host = exec_.backend == Backend::Cpu;
  std::vector<T> copy;
  if (!host) copy = b.to_host();
  T* d = host ? b.data() : copy.data();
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
  if (!host) b.from_host(exec_.backend, copy);
}

void Simulation::sync_ghosts(Buffer<float>& b) { sync_ghosts_impl(b); }
void Simulation::sync_ghosts(Buffer<Vec3>& b) { sync_ghosts_impl(b); }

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

// Every rank's owned values of b, placed by particle id (size: the whole fluid).
template <class T>
std::vector<T> Simulation::gathered_by_id(const Buffer<T>& b) const {
  const std::vector<T> h = b.to_host();
  const std::vector<int32_t> id = fluid_.id.to_host();
  const std::vector<float> own = owned_.to_host();
  struct Item {
    int32_t id;
    T v;
  };
  std::vector<Item> mine;
  for (size_t i = 0; i < h.size(); ++i)
    if (own[i] > 0.5f) mine.push_back({id[i], h[i]});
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

// The free surface of the whole fluid: the gathered particles, sorted on this rank.
SurfaceMesh Simulation::distributed_surface_mesh(float cube, float iso) const {
  const std::vector<Vec3> x = gathered_by_id(fluid_.x);
  const std::vector<float> rho = gathered_by_id(fluid_.rho);
  if (!comm_->root()) return {};
  const Backend b = exec_.backend;
  const int n = int(x.size());
  Buffer<Vec3> raw, sx;
  Buffer<float> raw_rho, srho;
  raw.from_host(b, x);
  raw_rho.from_host(b, rho);
  sx.reset(b, size_t(n));
  srho.reset(b, size_t(n));
  SortedGrid g;
  g.params = fluid_.grid.params;
  sort_by_cell(exec_, g, raw.data(), n);
  if (n > 0) {
    gather(exec_, g.perm.data(), raw.data(), sx.data(), n);
    gather(exec_, g.perm.data(), raw_rho.data(), srho.data(), n);
  }
  SurfaceOptions o = surface_;
  o.cube = cube;
  o.iso = iso;
  return reconstruct_surface(exec_, g.view(sx.data()), sx.data(), srho.data(), n, params_.mass,
                             params_.kernel, o);
}

void stage_domain_exchange(Simulation& sim) { sim.exchange_particles(); }
void stage_halo_density(Simulation& sim) {
  sim.sync_ghosts(sim.fluid().rho);
  sim.sync_ghosts(sim.fluid().p);
}

}  // namespace ferro
