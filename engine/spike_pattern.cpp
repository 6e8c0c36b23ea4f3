#include "engine/spike_pattern.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

namespace ferro {

SpikeFinder spike_finder(double spacing, double critical_wavelength, const double lo[2],
                         const double hi[2]) {
  SpikeFinder f;
  f.column = spacing;
  f.separation = 0.5 * (2.0 * critical_wavelength / std::sqrt(3.0));
  f.min_height = spacing;
  for (int a = 0; a < 2; ++a) {
    f.lo[a] = lo[a];
    f.hi[a] = hi[a];
  }
  return f;
}

std::vector<SpikeTip> find_spikes(const std::vector<Vec3>& x, const SpikeFinder& f) {
  const double inf = std::numeric_limits<double>::infinity();
  const int nx = std::max(1, int(std::ceil((f.hi[0] - f.lo[0]) / f.column)));
  const int ny = std::max(1, int(std::ceil((f.hi[1] - f.lo[1]) / f.column)));
  std::vector<double> top(size_t(nx) * ny, -inf);
  std::vector<int> who(top.size(), -1);  // the column's highest particle
  for (size_t i = 0; i < x.size(); ++i) {
    const int cx = std::clamp(int(std::floor((x[i].x - f.lo[0]) / f.column)), 0, nx - 1);
    const int cy = std::clamp(int(std::floor((x[i].y - f.lo[1]) / f.column)), 0, ny - 1);
    const size_t c = size_t(cy) * nx + cx;
    if (double(x[i].z) > top[c]) {
      top[c] = x[i].z;
      who[c] = int(i);
    }
  }
  // The map the tips are found on: each column's top averaged over the occupied columns within
  // 1.5 columns (a lone particle above the lattice, the noise of a flat layer's surface, rises a
  // spacing in one column but a ninth of that in the average; a spike is several columns wide).
  std::vector<double> smooth(top.size(), -inf);
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx) {
      if (who[size_t(cy) * nx + cx] < 0) continue;
      double sum = 0;
      int k = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int ex = cx + dx, ey = cy + dy;
          if (ex < 0 || ey < 0 || ex >= nx || ey >= ny || who[size_t(ey) * nx + ex] < 0) continue;
          sum += top[size_t(ey) * nx + ex], ++k;
        }
      smooth[size_t(cy) * nx + cx] = sum / k;
    }
  // Candidates: columns highest within the separation (ties to the lower index).
  const int r = int(std::floor(f.separation / f.column));
  const double r2 = (f.separation / f.column) * (f.separation / f.column);
  std::vector<size_t> cand;
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx) {
      const size_t c = size_t(cy) * nx + cx;
      if (who[c] < 0) continue;
      bool best = true;
      for (int dy = -r; dy <= r && best; ++dy)
        for (int dx = -r; dx <= r && best; ++dx) {
          const int ex = cx + dx, ey = cy + dy;
          if ((dx == 0 && dy == 0) || ex < 0 || ey < 0 || ex >= nx || ey >= ny ||
              double(dx * dx + dy * dy) > r2)
            continue;
          const size_t e = size_t(ey) * nx + ex;
          if (smooth[e] > smooth[c] || (smooth[e] == smooth[c] && e < c)) best = false;
        }
      if (best) cand.push_back(c);
    }
  // Voronoi cells over the occupied columns; drop the tips too low above their cell.
  std::vector<SpikeTip> tips;
  for (;;) {
    std::vector<double> low(cand.size(), inf), low_smooth(cand.size(), inf);
    for (size_t c = 0; c < top.size(); ++c) {
      if (who[c] < 0) continue;
      const Vec3& p = x[size_t(who[c])];
      size_t best = 0;
      double d2 = inf;
      for (size_t k = 0; k < cand.size(); ++k) {
        const Vec3& q = x[size_t(who[cand[k]])];
        const double dx = double(p.x) - q.x, dy = double(p.y) - q.y, e = dx * dx + dy * dy;
        if (e < d2) {
          d2 = e;
          best = k;
        }
      }
      if (cand.empty()) continue;
      low[best] = std::min(low[best], top[c]);
      low_smooth[best] = std::min(low_smooth[best], smooth[c]);
    }
    std::vector<size_t> keep;
    std::set<int> taken;  // two candidates may pick the same highest particle (coarse maps)
    tips.clear();
    for (size_t k = 0; k < cand.size(); ++k) {
      if (smooth[cand[k]] - low_smooth[k] < f.min_height) continue;
      // The tip is the highest particle among the candidate column and its neighbours (the
      // average may peak a column off the spike's top); its height is over the raw lowest.
      size_t tip = cand[k];
      const int cx = int(tip % nx), cy = int(tip / nx);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int ex = cx + dx, ey = cy + dy;
          if (ex < 0 || ey < 0 || ex >= nx || ey >= ny) continue;
          const size_t e = size_t(ey) * nx + ex;
          if (who[e] >= 0 && top[e] > top[tip]) tip = e;
        }
      if (!taken.insert(who[tip]).second) continue;  // dropped, and the cells recomputed
      keep.push_back(cand[k]);
      const Vec3& q = x[size_t(who[tip])];
      tips.push_back({q.x, q.y, q.z, top[tip] - low[k]});
    }
    if (keep.size() == cand.size()) break;
    cand = std::move(keep);
  }
  return tips;
}

double surface_relief(const std::vector<Vec3>& x, const SpikeFinder& f, double margin) {
  const int nx = std::max(1, int(std::ceil((f.hi[0] - f.lo[0]) / f.column)));
  const int ny = std::max(1, int(std::ceil((f.hi[1] - f.lo[1]) / f.column)));
  std::vector<double> top(size_t(nx) * ny, -std::numeric_limits<double>::infinity());
  for (const Vec3& p : x) {
    if (p.x - f.lo[0] < margin || f.hi[0] - p.x < margin || p.y - f.lo[1] < margin ||
        f.hi[1] - p.y < margin)
      continue;
    const int cx = std::clamp(int(std::floor((p.x - f.lo[0]) / f.column)), 0, nx - 1);
    const int cy = std::clamp(int(std::floor((p.y - f.lo[1]) / f.column)), 0, ny - 1);
    double& t = top[size_t(cy) * nx + cx];
    t = std::max(t, double(p.z));
  }
  double sum = 0, sum2 = 0;
  int n = 0;
  for (double t : top)
    if (std::isfinite(t)) sum += t, sum2 += t * t, ++n;
  if (n == 0) return 0;
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

std::vector<int> voronoi_neighbours(const std::vector<double>& px, const std::vector<double>& py) {
  const size_t n = px.size();
  std::vector<int> deg(n, 0);
  if (n < 3) {
    for (size_t i = 0; i < n; ++i) deg[i] = int(n) - 1;
    return deg;
  }
  // Bowyer-Watson with a super-triangle far outside the points (vertices n, n+1, n+2).
  double lo[2] = {px[0], py[0]}, hi[2] = {px[0], py[0]};
  for (size_t i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], px[i]), hi[0] = std::max(hi[0], px[i]);
    lo[1] = std::min(lo[1], py[i]), hi[1] = std::max(hi[1], py[i]);
  }
  const double span = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-12});
  const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
  std::vector<double> X(px), Y(py);
  // Far enough that no hull edge of the points is lost to a super vertex's circle.
  X.insert(X.end(), {cx - 1e4 * span, cx + 1e4 * span, cx});
  Y.insert(Y.end(), {cy - 1e4 * span, cy - 1e4 * span, cy + 1e4 * span});
  using Tri = std::array<size_t, 3>;
  std::vector<Tri> tris{{n, n + 1, n + 2}};
  // Whether point p lies strictly inside the circumcircle of t (counter-clockwise or not).
  const auto inside = [&](const Tri& t, size_t p) {
    const double ax = X[t[0]] - X[p], ay = Y[t[0]] - Y[p];
    const double bx = X[t[1]] - X[p], by = Y[t[1]] - Y[p];
    const double cx2 = X[t[2]] - X[p], cy2 = Y[t[2]] - Y[p];
    const double det = (ax * ax + ay * ay) * (bx * cy2 - cx2 * by) -
                       (bx * bx + by * by) * (ax * cy2 - cx2 * ay) +
                       (cx2 * cx2 + cy2 * cy2) * (ax * by - bx * ay);
    const double orient =
        (X[t[1]] - X[t[0]]) * (Y[t[2]] - Y[t[0]]) - (X[t[2]] - X[t[0]]) * (Y[t[1]] - Y[t[0]]);
    return orient > 0 ? det > 0 : det < 0;
  };
  for (size_t p = 0; p < n; ++p) {
    std::vector<Tri> keep;
    std::vector<std::pair<size_t, size_t>> edges;
    for (const Tri& t : tris) {
      if (!inside(t, p)) {
        keep.push_back(t);
        continue;
      }
      for (int e = 0; e < 3; ++e) {
        const size_t a = t[e], b = t[(e + 1) % 3];
        edges.emplace_back(std::min(a, b), std::max(a, b));
      }
    }
    // The cavity's boundary: edges of exactly one removed triangle.
    std::sort(edges.begin(), edges.end());
    for (size_t k = 0; k < edges.size();) {
      size_t m = k + 1;
      while (m < edges.size() && edges[m] == edges[k]) ++m;
      if (m - k == 1) keep.push_back({edges[k].first, edges[k].second, p});
      k = m;
    }
    tris = std::move(keep);
  }
  std::set<std::pair<size_t, size_t>> links;
  for (const Tri& t : tris)
    for (int e = 0; e < 3; ++e) {
      const size_t a = t[e], b = t[(e + 1) % 3];
      if (a < n && b < n) links.insert({std::min(a, b), std::max(a, b)});
    }
  for (const auto& [a, b] : links) ++deg[a], ++deg[b];
  return deg;
}

PatternStats pattern_stats(const std::vector<SpikeTip>& tips, const SpikeFinder& f, double margin) {
  PatternStats s;
  s.tips = int(tips.size());
  std::vector<double> px, py;
  for (const SpikeTip& t : tips) px.push_back(t.x), py.push_back(t.y);
  const std::vector<int> deg = voronoi_neighbours(px, py);
  int six = 0;
  for (size_t i = 0; i < tips.size(); ++i) {
    const SpikeTip& t = tips[i];
    if (t.x - f.lo[0] < margin || f.hi[0] - t.x < margin || t.y - f.lo[1] < margin ||
        f.hi[1] - t.y < margin)
      continue;
    ++s.interior;
    six += deg[i] == 6;
    double nn = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < tips.size(); ++j)
      if (j != i) nn = std::min(nn, std::hypot(tips[j].x - t.x, tips[j].y - t.y));
    s.mean_nn_distance += std::isfinite(nn) ? nn : 0;
    s.mean_height += t.height;
  }
  if (s.interior > 0) {
    s.six_fraction = double(six) / s.interior;
    s.mean_nn_distance /= s.interior;
    s.mean_height /= s.interior;
  }
  return s;
}

double gollwitzer_amplitude(double eps, double kc) {
  if (eps <= 0) return 0;
  const double b1 = 0.0889, b2 = 0.0873, b = b2 * (1 + eps);
  return (b + std::sqrt(b * b + 4 * b1 * eps)) / (2 * b1) / kc;
}

}  // namespace ferro
