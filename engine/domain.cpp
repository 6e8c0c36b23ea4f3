// The communicator (MPI or one rank) and the Morton-curve split (engine/domain.h).
#include "engine/domain.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#ifdef FERRO_HAVE_MPI
#include <mpi.h>
#endif

namespace ferro {

namespace {
Comm g_world(0, 1, false);
const Comm g_self(0, 1, false);
bool g_started_mpi = false;

// Whether an MPI launcher started this process (Open MPI, MPICH/Hydra, PMIx, Slurm).
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

bool comm_has_mpi() {
#ifdef FERRO_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void comm_init(int* argc, char*** argv) {
#ifdef FERRO_HAVE_MPI
  if (!launched_by_mpi()) return;
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) {
    MPI_Init(argc, argv);
    g_started_mpi = true;
  }
  int r = 0, s = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  g_world = Comm(r, s, true);
#else
  (void)argc;
  (void)argv;
#endif
}

void comm_finalize() {
#ifdef FERRO_HAVE_MPI
  if (g_started_mpi) {
    MPI_Finalize();
    g_started_mpi = false;
  }
#endif
  g_world = Comm(0, 1, false);
}

const Comm& Comm::world() { return g_world; }
const Comm& Comm::self() { return g_self; }

#ifdef FERRO_HAVE_MPI
#define FERRO_REDUCE(T, MT, OP)                                 \
  T out = v;                                                    \
  if (mpi_) MPI_Allreduce(&v, &out, 1, MT, OP, MPI_COMM_WORLD); \
  return out;
#else
#define FERRO_REDUCE(T, MT, OP) return v;
#endif

double Comm::max(double v) const { FERRO_REDUCE(double, MPI_DOUBLE, MPI_MAX) }
double Comm::min(double v) const { FERRO_REDUCE(double, MPI_DOUBLE, MPI_MIN) }
double Comm::sum(double v) const { FERRO_REDUCE(double, MPI_DOUBLE, MPI_SUM) }
long long Comm::sum(long long v) const { FERRO_REDUCE(long long, MPI_LONG_LONG, MPI_SUM) }
int Comm::max(int v) const { FERRO_REDUCE(int, MPI_INT, MPI_MAX) }
#undef FERRO_REDUCE

void Comm::sum_in_place(std::vector<long long>& v) const {
#ifdef FERRO_HAVE_MPI
  if (mpi_ && !v.empty())
    MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)v;
#endif
}

std::vector<char> Comm::allgatherv(const void* data, size_t bytes,
                                   std::vector<size_t>* sizes) const {
  if (!mpi_) {
    if (sizes) *sizes = {bytes};
    const char* p = static_cast<const char*>(data);
    return std::vector<char>(p, p + bytes);
  }
#ifdef FERRO_HAVE_MPI
  // Counts in bytes as int: a rank's share above 2 GiB would need MPI 4's large counts.
  if (bytes > size_t(2147483647)) throw std::runtime_error("allgatherv: more than 2 GiB a rank");
  int mine = int(bytes);
  std::vector<int> counts(size_), displs(size_);
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  long long total = 0;
  for (int r = 0; r < size_; ++r) {
    displs[r] = int(total);
    total += counts[r];
  }
  if (total > 2147483647LL) throw std::runtime_error("allgatherv: more than 2 GiB in all");
  std::vector<char> out(size_t(total) + 1);
  MPI_Allgatherv(data, mine, MPI_BYTE, out.data(), counts.data(), displs.data(), MPI_BYTE,
                 MPI_COMM_WORLD);
  out.resize(size_t(total));
  if (sizes) sizes->assign(counts.begin(), counts.end());
  return out;
#else
  return {};
#endif
}

std::vector<std::vector<char>> Comm::alltoallv(const std::vector<std::vector<char>>& send) const {
  if (!mpi_) return {send.empty() ? std::vector<char>{} : send[0]};
#ifdef FERRO_HAVE_MPI
  std::vector<int> sc(size_), rc(size_), sd(size_), rd(size_);
  long long st = 0;
  for (int r = 0; r < size_; ++r) {
    sc[r] = int(send[r].size());
    sd[r] = int(st);
    st += sc[r];
  }
  MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, MPI_COMM_WORLD);
  long long rt = 0;
  for (int r = 0; r < size_; ++r) {
    rd[r] = int(rt);
    rt += rc[r];
  }
  if (st > 2147483647LL || rt > 2147483647LL)
    throw std::runtime_error("alltoallv: more than 2 GiB a rank");
  std::vector<char> sbuf(size_t(st) + 1), rbuf(size_t(rt) + 1);
  for (int r = 0; r < size_; ++r)
    if (sc[r]) std::memcpy(sbuf.data() + sd[r], send[r].data(), size_t(sc[r]));
  MPI_Alltoallv(sbuf.data(), sc.data(), sd.data(), MPI_BYTE, rbuf.data(), rc.data(), rd.data(),
                MPI_BYTE, MPI_COMM_WORLD);
  std::vector<std::vector<char>> recv(size_);
  for (int r = 0; r < size_; ++r) recv[r].assign(rbuf.data() + rd[r], rbuf.data() + rd[r] + rc[r]);
  return recv;
#else
  return {};
#endif
}

void Comm::barrier() const {
#ifdef FERRO_HAVE_MPI
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void Comm::abort(int code) const {
#ifdef FERRO_HAVE_MPI
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

// ---- the split ----

namespace {
uint64_t spread3(uint64_t v) {  // 21 bits -> every third of 63 bits
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

void SfcPartition::init(Vec3 lo_, Vec3 hi, float halo, int ranks) {
  lo = lo_;
  cell = halo;
  auto count = [&](float a, float b) { return std::max(1, int(std::ceil((b - a) / cell))); };
  nx = count(lo.x, hi.x);
  ny = count(lo.y, hi.y);
  nz = count(lo.z, hi.z);
  if (double(nx) * ny * nz > 64e6)
    throw std::runtime_error("domain split: more than 64 million cells one halo wide");
  std::vector<std::pair<uint64_t, int>> keyed(static_cast<size_t>(cells()));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int c = (k * ny + j) * nx + i;
        keyed[c] = {spread3(i) | spread3(j) << 1 | spread3(k) << 2, c};
      }
  std::sort(keyed.begin(), keyed.end());
  cells_along_curve.resize(keyed.size());
  for (size_t q = 0; q < keyed.size(); ++q) cells_along_curve[q] = keyed[q].second;
  // Until balanced: equal runs of cells.
  owner_of_cell.assign(size_t(cells()), 0);
  for (size_t q = 0; q < keyed.size(); ++q)
    owner_of_cell[cells_along_curve[q]] = int(q * size_t(ranks) / keyed.size());
}

int SfcPartition::cell_of(Vec3 x) const {
  auto idx = [&](float v, float o, int n) {
    const float f = std::floor((v - o) / cell);
    return f < 0 ? 0 : (f >= float(n) ? n - 1 : int(f));  // NaN lands in cell 0
  };
  return (idx(x.z, lo.z, nz) * ny + idx(x.y, lo.y, ny)) * nx + idx(x.x, lo.x, nx);
}

void SfcPartition::ghost_ranks(Vec3 x, int me, std::vector<int>& out) const {
  out.clear();
  const int c = cell_of(x);
  const int i = c % nx, j = (c / nx) % ny, k = c / (nx * ny);
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const int a = i + di, b = j + dj, e = k + dk;
        if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) continue;
        const int r = owner_of_cell[(e * ny + b) * nx + a];
        if (r != me && std::find(out.begin(), out.end(), r) == out.end()) out.push_back(r);
      }
  std::sort(out.begin(), out.end());
}

long long SfcPartition::balance(const std::vector<long long>& count_per_cell, int ranks) {
  long long total = 0;
  for (long long v : count_per_cell) total += v;
  long long before = 0;
  std::vector<long long> held(size_t(ranks), 0);
  for (int c : cells_along_curve) {
    // The rank whose share [r total/ranks, (r+1) total/ranks) holds this cell's first particle.
    const int r = total > 0 ? int(std::min<long long>(ranks - 1, before * ranks / total)) : 0;
    owner_of_cell[c] = r;
    before += count_per_cell[c];
    held[size_t(r)] += count_per_cell[c];
  }
  return *std::max_element(held.begin(), held.end());
}

}  // namespace ferro
