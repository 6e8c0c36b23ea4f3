// One scene across processes (issue 19): the communicator the engine talks through, and the
// spatial split of the fluid along a Morton curve over coarse cells one halo wide.
// Without MPI in the build, or when ferro is not started by mpirun, Comm::world() is one rank
// and every collective is the identity, so the single-process paths stay as they were.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "kernels/vec.h"

namespace ferro {

class Comm {
 public:
  // MPI_COMM_WORLD after comm_init() under a launcher; one rank otherwise.
  static const Comm& world();
  // Always one rank (the reference runs of the tests, inside a distributed process).
  static const Comm& self();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  bool distributed() const { return size_ > 1; }

  double max(double v) const;
  double min(double v) const;
  double sum(double v) const;
  long long sum(long long v) const;
  int max(int v) const;
  void sum_in_place(std::vector<long long>& v) const;
  // Every rank's bytes, concatenated in rank order, on every rank; sizes: bytes per rank.
  std::vector<char> allgatherv(const void* data, size_t bytes,
                               std::vector<size_t>* sizes = nullptr) const;
  // send[r] goes to rank r; returns what each rank sent here (recv[r] from rank r).
  std::vector<std::vector<char>> alltoallv(const std::vector<std::vector<char>>& send) const;
  void barrier() const;
  // Ends every rank of the job (MPI_Abort) with `code`; one rank alone exits with it.
  [[noreturn]] void abort(int code) const;

  Comm(int rank, int size, bool mpi) : rank_(rank), size_(size), mpi_(mpi) {}

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

// MPI_Init when the process was started by an MPI launcher (mpirun, mpiexec, srun); a plain
// `ferro` does not touch MPI. comm_finalize: MPI_Finalize if comm_init started it.
void comm_init(int* argc, char*** argv);
void comm_finalize();
// Whether this build has MPI (FERRO_MPI at configure time).
bool comm_has_mpi();

// The split: the box [lo, hi] in cubic cells at least `halo` wide, each cell owned by one rank,
// ranks holding consecutive runs of cells along the Morton (Z-order) curve. A particle in a
// cell is a ghost of every other rank that owns one of the 27 cells around it: every particle
// within `halo` of a rank's particle is then on that rank (the cells are at least that wide).
struct SfcPartition {
  Vec3 lo{0, 0, 0};
  float cell = 1;  // m
  int nx = 1, ny = 1, nz = 1;
  std::vector<int> owner_of_cell;      // rank per linear cell index
  std::vector<int> cells_along_curve;  // linear cell indices in Morton order

  void init(Vec3 lo, Vec3 hi, float halo, int ranks);
  int cells() const { return nx * ny * nz; }
  int cell_of(Vec3 x) const;  // clamped into the box
  int owner(Vec3 x) const { return owner_of_cell[cell_of(x)]; }
  // The ranks other than `me` owning a cell around x's cell (each once, ascending).
  void ghost_ranks(Vec3 x, int me, std::vector<int>& out) const;
  // New owners from the particles per cell (summed over ranks): each rank a run of cells
  // along the curve holding as near total/ranks particles as the cells allow. Returns the
  // fullest rank's count under the new owners.
  long long balance(const std::vector<long long>& count_per_cell, int ranks);
};

}  // namespace ferro
