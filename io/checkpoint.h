// Checkpoint files (HDF5): named arrays and scalars, written to a temporary file and renamed,
// with a checksum over every dataset so that a truncated or corrupted file is detected.
// The engine decides what goes in (engine/checkpoint.cpp); this layer only stores it.
#pragma once
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ferro {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CheckpointData {
  // A stored scalar; throws CheckpointError if the checkpoint lacks it.
  double scalar(const std::string& key) const;
  // A stored scalar, or `fallback` when absent (values later formats added).
  double scalar_or(const std::string& key, double fallback) const {
    auto it = scalars.find(key);
    return it == scalars.end() ? fallback : it->second;
  }
  std::map<std::string, double> scalars;
  std::map<std::string, std::string> strings;
  std::map<std::string, std::vector<float>> f32;
  std::map<std::string, std::vector<int32_t>> i32;
  std::map<std::string, std::vector<double>> f64;
};

// Whether this build can write and read checkpoints (HDF5 found at configure time).
bool checkpoints_available();
// Writes `path` (via path + ".tmp", renamed). Throws CheckpointError.
void write_checkpoint(const std::string& path, const CheckpointData& d);
// Reads and verifies a checkpoint. Throws CheckpointError if it cannot be read, is truncated,
// or its checksum does not match.
CheckpointData read_checkpoint(const std::string& path);

}  // namespace ferro
