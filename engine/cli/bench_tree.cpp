// `ferro bench --tree`: the Barnes-Hut dipole field (build, moments + sweep, force) against
// all-pairs on a magnetized fluid layer, per backend, size and opening angle. The error is
// measured on up to 2048 sampled particles against their direct all-pairs sums.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "engine/accuracy_metrics.h"
#include "engine/cli/bench.h"
#include "engine/dipole_tree.h"
#include "engine/magnetics.h"
#include "git_rev.h"
#include "kernels/magnet_set.h"

namespace ferro {

namespace {
// A jittered layer, 4:4:1, at 1 mm spacing, magnetized as chi = 1 by a bar below
// (m = chi V H_ext): the shape of the magnet cases at any size.
void tree_bench_cloud(long n_req, std::vector<Vec3>& x, std::vector<Vec3>& m) {
  const float s = 1e-3f;
  const int side = std::max(2, int(std::lround(std::cbrt(double(n_req) * 4.0))));
  const int nz = std::max(1, side / 4);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  const float L = side * s;
  const MagnetSet mags =
      single_bar({0.5f * L, 0.5f * L, -0.25f * L}, {0.1f * L, 0.1f * L, 0.2f * L}, {0, 0, 9e5f});
  x.clear();
  m.clear();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        const Vec3 p{(i + 0.5f + u(rng)) * s, (j + 0.5f + u(rng)) * s, (k + 0.5f + u(rng)) * s};
        x.push_back(p);
        m.push_back((s * s * s) * external_field(mags, p));
      }
}

}  // namespace

int run_bench_tree(const BenchOptions& o) {
  std::printf("%-6s %-24s %9s %5s %9s %9s %9s %10s %10s %10s %11s %8s %7s %8s\n", "backend",
              "device", "particles", "theta", "build ms", "field ms", "force ms", "field err",
              "total err", "force err", "allpairs ms", "speedup", "B/part", "commit");
  for (Backend b : bench_backends(o.backend))
    for (long n_req : o.particles) {
      std::vector<Vec3> hx, hm;
      tree_bench_cloud(n_req, hx, hm);
      const int n = int(hx.size());
      const Exec ex{b};
      Buffer<Vec3> x, m, H(b, n), F(b, n);
      x.from_host(b, hx);
      m.from_host(b, hm);
      // Reference on sampled targets (every particle for small clouds).
      const int nt = std::min(n, 2048);
      std::vector<int32_t> ht(nt);
      for (int k = 0; k < nt; ++k) ht[k] = int32_t((long long)k * n / nt);
      Buffer<int32_t> t;
      t.from_host(b, ht);
      Buffer<Vec3> Hr(b, nt), Fr(b, nt);
      dipole_field_direct_at(ex, x.data(), m.data(), n, t.data(), nt, Hr.data());
      dipole_force_direct_at(ex, x.data(), m.data(), n, t.data(), nt, Fr.data());
      const std::vector<Vec3> href = Hr.to_host(), fref = Fr.to_host();
      const int reps = b == Backend::Cpu ? std::max(1, std::min(o.steps, 3)) : o.steps;
      // All-pairs: timed up to all_pairs_max, else extrapolated as n^2 from the sampled sweep.
      double ap_ms = 0;
      bool ap_est = n > o.all_pairs_max;
      DipoleField_AllPairs ap;
      if (!ap_est) {
        ap.field(ex, x.data(), m.data(), n, H.data());
        ap_ms = timed_ms(b, b == Backend::Cpu ? 1 : 3, [&] {
          ap.field(ex, x.data(), m.data(), n, H.data());
        })[b == Backend::Cpu ? 0 : 1];
      } else {
        const double samp = timed_ms(b, 1, [&] {
          dipole_field_direct_at(ex, x.data(), m.data(), n, t.data(), nt, Hr.data());
        })[0];
        ap_ms = samp * double(n) / nt;
      }
      for (double theta : o.theta) {
        DipoleField_BarnesHut bh{static_cast<float>(theta)};
        bh.prepare(ex, x.data(), n);
        bh.field(ex, x.data(), m.data(), n, H.data());  // warm-up
        const std::vector<double> tb = timed_ms(b, reps, [&] { bh.prepare(ex, x.data(), n); });
        const std::vector<double> tf =
            timed_ms(b, reps, [&] { bh.field(ex, x.data(), m.data(), n, H.data()); });
        const std::vector<double> tF =
            timed_ms(b, reps, [&] { bh.force(ex, x.data(), m.data(), n, F.data()); });
        // The build's share that makes the interaction lists (one traversal per group).
        DipoleTree lt;
        lt.build(ex, x.data(), n);
        const std::vector<double> tl =
            timed_ms(b, reps, [&] { lt.make_lists(ex, static_cast<float>(theta)); });
        const double lists = tl[tl.size() / 2];
        const std::vector<Vec3> hh = H.to_host(), hf = F.to_host();
        std::vector<Vec3> sh(nt), sf(nt);
        for (int k = 0; k < nt; ++k) sh[k] = hh[ht[k]], sf[k] = hf[ht[k]];
        const double eh = field_error(sh, href).rel_rms, ef = field_error(sf, fref).rel_rms;
        // The same error relative to the total field the particles feel, H_ext + H_fluid
        // (H_ext = m / V with chi = 1).
        std::vector<Vec3> tot(nt), sht(nt);
        const float iV = 1e9f;  // 1 / (1 mm)^3
        for (int k = 0; k < nt; ++k)
          tot[k] = href[k] + iV * hm[ht[k]], sht[k] = sh[k] + iV * hm[ht[k]];
        const double et = field_error(sht, tot).rel_rms;
        const double build = tb[tb.size() / 2], field = tf[tf.size() / 2],
                     force = tF[tF.size() / 2];
        const double bytes = double(bh.tree().bytes()) / n;
        double far_pt = 0, near_pt = 0;
        bh.tree().list_stats(far_pt, near_pt);
        std::printf(
            "%-6s %-24.24s %9d %5.2f %9.2f %9.2f %9.2f %10.2e %10.2e %10.2e %10.1f%s %8.1f "
            "%7.0f %8s\n",
            backend_name(b), device_name(b).c_str(), n, theta, build, field, force, eh, et, ef,
            ap_ms, ap_est ? "*" : " ", ap_ms / (build + field), bytes, FERRO_GIT_REV);
        std::printf(
            "{\"bench\":\"tree\",\"backend\":\"%s\",\"device\":\"%s\",\"particles\":%d,"
            "\"theta\":%.3f,\"build_ms\":%.4f,\"lists_ms\":%.4f,\"field_ms\":%.4f,\"force_ms\":%."
            "4f,"
            "\"field_rel_rms\":%.3e,\"total_field_rel_rms\":%.3e,\"force_rel_rms\":%.3e,\"all_"
            "pairs_field_ms\":%.3f,"
            "\"all_pairs_estimated\":%s,\"tree_nodes\":%d,\"tree_bytes_per_particle\":%.1f,"
            "\"far_nodes_per_target\":%.1f,\"near_pairs_per_target\":%.1f,"
            "\"sampled_targets\":%d,\"reps\":%d,\"commit\":\"%s\"}\n",
            backend_name(b), device_name(b).c_str(), n, theta, build, lists, field, force, eh, et,
            ef, ap_ms, ap_est ? "true" : "false", bh.tree().nodes(), bytes, far_pt, near_pt, nt,
            reps, FERRO_GIT_REV);
        std::fflush(stdout);
      }
    }
  std::printf(
      "field ms: moments + sweep with the tree built (build ms: sort + topology + lists, once "
      "per solve; lists_ms in the JSON lines: the lists' share); * all-pairs extrapolated from the "
      "sampled targets\n");
  return 0;
}

}  // namespace ferro
