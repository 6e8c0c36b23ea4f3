// External magnets over time: the case's [[magnet]] tables and their keyframes turned into
// the kernels' MagnetSet at any instant (host side, evaluated once per step).
#pragma once
#include <vector>

#include "io/case.h"
#include "io/point_data.h"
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

// The magnets' bodies at one instant as a triangle mesh (the run's magnets.pvd, so ParaView and
// scripts/render.py draw them): a bar as its box, flat-shaded (four vertices of its own per
// face), a dipole with a radius as a sphere; point dipoles and uniform fields have no body and
// add nothing. Point arrays: "magnet" (the index in the case's [[magnet]] list) and "pole",
// the outward normal's cosine with the magnetization (moment) direction: +1 on the north face,
// -1 on the south face, 0 on the sides.
PointCloud magnet_body_cloud(const MagnetSet& s);
// Whether any magnet of the case has a body to draw (a bar, or a dipole with a radius).
bool magnets_have_bodies(const Case& c);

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
