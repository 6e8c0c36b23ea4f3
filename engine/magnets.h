// External magnets over time: the case's [[magnet]] tables and their keyframes turned into
// the kernels' MagnetSet at any instant (host side, evaluated once per step).
#pragma once
#include <vector>

#include "io/case.h"
#include "kernels/magnet_set.h"

namespace ferro {

// Whether a magnet's body, anywhere along its keyed path, comes within `margin` m of the
// container (then it gets boundary particles and a contact force).
bool body_reaches_domain(const MagnetSpec& m, const Case& c, double margin);
// Times that sample a magnet's motion: 64 per keyframe segment, and the keys themselves.
std::vector<double> track_sample_times(const MagnetSpec& m);

// Boundary samples filling a body's outer `layers` spacings, as offsets from the magnet's
// position (world frame), with their cell volumes (m^3).
struct BodySample {
  std::vector<Vec3> offset;
  std::vector<float> volume;
};
BodySample sample_body(const MagnetSpec& m, double spacing, int layers);

class MagnetTrack {
 public:
  explicit MagnetTrack(const MagnetSpec& spec);
  // The magnet at time t (s). Between keys: position by cubic Hermite with monotone tangents
  // per coordinate (engine/magnets.cpp), so the velocity is continuous and the path stays
  // between its keys; the moment
  // (magnetization, field) direction by slerp and its magnitude linearly, both in an eased
  // parameter (smoothstep), so its rate of change is continuous too. Outside the keys the
  // nearest key's values hold. An implicit key at t = 0 holds the magnet's own values when
  // the first key comes later.
  Magnet at(double t) const;
  Vec3d position(double t) const;
  Vec3d velocity(double t) const;  // m/s
  bool moves() const { return keys_.size() > 1; }
  const MagnetSpec& spec() const { return spec_; }

 private:
  struct Key {
    double t;
    Vec3d p, v;  // position, vector value (moment, magnetization or field)
  };
  Vec3d vector_value(double t) const;
  int segment(double t) const;  // k such that keys_[k].t <= t < keys_[k+1].t
  Vec3d tangent(int k) const;
  MagnetSpec spec_;
  std::vector<Key> keys_;
};

class MagnetSystem {
 public:
  explicit MagnetSystem(const std::vector<MagnetSpec>& specs);
  MagnetSet at(double t) const;
  bool moves() const;
  int size() const { return static_cast<int>(tracks_.size()); }
  const MagnetTrack& track(int k) const { return tracks_[k]; }

 private:
  std::vector<MagnetTrack> tracks_;
};

}  // namespace ferro
