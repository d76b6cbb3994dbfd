// The batched force loop (contact_batch.hpp, dem_system.cpp) against the per-contact law
// (contact_model.hpp hertz_contact): same bits for every lane width, and run(k) == k x step().
#include <gtest/gtest.h>

#include <random>

#include "gx/sim/contact_batch.hpp"
#include "gx/sim/contact_model.hpp"
#include "gx/sim/dem_system.hpp"
#include "sim_test_util.hpp"

using namespace gx::sim;

namespace {

struct Case {
  double d[3], ri, rj, vr[3], wi[3], wj[3], xi[3];
};

// The former per-contact loop of dem_system.cpp written out with hertz_contact: the oracle.
void reference(const PairCoefficients& pc, const ContactModelSpec& spec, const DampingPrefactors& dp, double reff,
               double dt, const Case& c, double f[3], double ti[3], double tj[3], double xi[3]) {
  const double rsum = c.ri + c.rj;
  const double rsq = c.d[0] * c.d[0] + c.d[1] * c.d[1] + c.d[2] * c.d[2];
  const double r = std::sqrt(rsq), rinv = 1.0 / r;
  const double delta = rsum - r;
  const double en[3] = {c.d[0] * rinv, c.d[1] * rinv, c.d[2] * rinv};
  const double cri = c.ri - 0.5 * delta, crj = c.rj - 0.5 * delta;
  const double wr[3] = {cri * c.wi[0] + crj * c.wj[0], cri * c.wi[1] + crj * c.wj[1], cri * c.wi[2] + crj * c.wj[2]};
  for (int k = 0; k < 3; ++k) xi[k] = c.xi[k];
  double tq[3];
  hertz_contact<TangentialModel::history>(pc, spec, delta, reff, dp, en, c.vr, wr, dt, xi, f, tq);
  for (int k = 0; k < 3; ++k) {
    ti[k] = cri * tq[k];
    tj[k] = crj * tq[k];
  }
}

template <class T>
T lane_set(const double* v);  // v[0..lanes)
template <>
double lane_set<double>(const double* v) {
  return v[0];
}
#if GX_SIM_HAVE_D2
template <>
batch::D2 lane_set<batch::D2>(const double* v) {
  return _mm_set_pd(v[1], v[0]);
}
template <>
batch::D4 lane_set<batch::D4>(const double* v) {
  return {_mm_set_pd(v[1], v[0]), _mm_set_pd(v[3], v[2])};
}
void lane_get(double x, double* v) { v[0] = x; }
void lane_get(batch::D2 x, double* v) { _mm_storeu_pd(v, x.v); }
void lane_get(batch::D4 x, double* v) {
  _mm_storeu_pd(v, x.lo.v);
  _mm_storeu_pd(v + 2, x.hi.v);
}
#else
void lane_get(double x, double* v) { v[0] = x; }
#endif

// Runs contacts cs[0..L) through batch::contact with lane type T, compares with the oracle.
template <class T, int L>
void check_lanes(const PairCoefficients& pc, const ContactModelSpec& spec, double meff, double dt, const Case* cs,
                 int& slipped) {
  const batch::BatchCoefficients bc = batch::batch_coefficients(pc, spec);
  const DampingPrefactors dp = damping_prefactors(pc, meff);
  auto field = [&](auto get) {
    double v[L];
    for (int l = 0; l < L; ++l) v[l] = get(cs[l]);
    return lane_set<T>(v);
  };
  batch::Vec3<T> d{field([](const Case& c) { return c.d[0]; }), field([](const Case& c) { return c.d[1]; }),
                   field([](const Case& c) { return c.d[2]; })};
  const T rsq = d.x * d.x + d.y * d.y + d.z * d.z;
  const T ri = field([](const Case& c) { return c.ri; }), rj = field([](const Case& c) { return c.rj; });
  batch::Vec3<T> vr{field([](const Case& c) { return c.vr[0]; }), field([](const Case& c) { return c.vr[1]; }),
                    field([](const Case& c) { return c.vr[2]; })};
  batch::Vec3<T> wi{field([](const Case& c) { return c.wi[0]; }), field([](const Case& c) { return c.wi[1]; }),
                    field([](const Case& c) { return c.wi[2]; })};
  batch::Vec3<T> wj{field([](const Case& c) { return c.wj[0]; }), field([](const Case& c) { return c.wj[1]; }),
                    field([](const Case& c) { return c.wj[2]; })};
  batch::Vec3<T> xi{field([](const Case& c) { return c.xi[0]; }), field([](const Case& c) { return c.xi[1]; }),
                    field([](const Case& c) { return c.xi[2]; })};
  // Polydisperse pair constants through the batched formula; the oracle uses damping_prefactors.
  T reff, dn, dtp;
  const T mi = batch::splat<T>(2 * meff), mj = batch::splat<T>(2 * meff);
  batch::pair_reff_damping<T>(bc, ri, rj, mi, mj, reff, dn, dtp);
  const batch::ContactOut<T> o =
      batch::contact<TangentialModel::history, T>(bc, d, rsq, ri, rj, vr, wi, wj, reff, dn, dtp, batch::splat<T>(dt), xi);
  double got[13][L];
  lane_get(o.f.x, got[0]); lane_get(o.f.y, got[1]); lane_get(o.f.z, got[2]);
  lane_get(o.ti.x, got[3]); lane_get(o.ti.y, got[4]); lane_get(o.ti.z, got[5]);
  lane_get(o.tj.x, got[6]); lane_get(o.tj.y, got[7]); lane_get(o.tj.z, got[8]);
  lane_get(xi.x, got[9]); lane_get(xi.y, got[10]); lane_get(xi.z, got[11]);
  double rf[L];
  lane_get(reff, rf);
  for (int l = 0; l < L; ++l) {
    double f[3], ti[3], tj[3], x[3];
    const double reff_l = cs[l].ri * cs[l].rj / (cs[l].ri + cs[l].rj);
    ASSERT_EQ(rf[l], reff_l);
    reference(pc, spec, dp, reff_l, dt, cs[l], f, ti, tj, x);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(got[k][l], f[k]) << "lane " << l << " of " << L;
      ASSERT_EQ(got[3 + k][l], ti[k]);
      ASSERT_EQ(got[6 + k][l], tj[k]);
      ASSERT_EQ(got[9 + k][l], x[k]);
    }
    // Slip: the history was rescaled onto the Coulomb limit, |k_t xi| == mu |F_n| (to rounding).
    const double xm = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const double xm0 = std::sqrt(cs[l].xi[0] * cs[l].xi[0] + cs[l].xi[1] * cs[l].xi[1] + cs[l].xi[2] * cs[l].xi[2]);
    slipped += pc.mu > 0 && pc.mu < 1 && xm < 0.9 * xm0;
  }
}

}  // namespace

TEST(ForceKernel, BatchedContactMatchesPerContactLawBitForBit) {
  // Random contacts (overlaps up to 1 % d, sliding and sticking histories), checked in the scalar,
  // two-lane and four-lane forms against hertz_contact: the identity the force loop relies on
  // (exact equality: same IEEE operations in the same order).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1), ur(0.0010, 0.0013);
  for (double mu : {0.0, 0.1, 0.5, 5.0})
    for (bool limit : {false, true})
      for (bool damp : {true, false}) {
        const Material m = gx::sim::test::table1(0.6, mu, 63e6);
        PairCoefficients pc{effective_youngs_modulus(m, m), effective_shear_modulus(m, m), restitution_beta(m.restitution), mu};
        ContactModelSpec spec;
        spec.limit_force = limit;
        spec.tangential_damping = damp;
        std::vector<Case> cs(64);
        for (auto& c : cs) {
          c.ri = ur(rng);
          c.rj = ur(rng);
          const double dist = (c.ri + c.rj) * (1.0 - 0.01 * (0.5 + 0.5 * u(rng)));
          double a[3] = {u(rng), u(rng), u(rng)};
          const double na = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
          for (int k = 0; k < 3; ++k) {
            c.d[k] = dist * a[k] / na;
            c.vr[k] = 0.3 * u(rng);
            c.wi[k] = 100 * u(rng);
            c.wj[k] = 100 * u(rng);
            c.xi[k] = std::pow(10.0, -8 + 3 * (0.5 + 0.5 * u(rng))) * u(rng);  // 1e-8..1e-5 m: slips and sticks
          }
        }
        int slipped = 0;
        const double meff = 0.5 * m.density * 4.0 / 3.0 * kPi * std::pow(0.00115, 3);
        for (std::size_t k = 0; k < cs.size(); ++k) check_lanes<double, 1>(pc, spec, meff, 1e-6, &cs[k], slipped);
        if (mu > 0 && mu < 1) EXPECT_GT(slipped, 5) << "mu " << mu;  // both branches of the law exercised
        if (mu > 0 && mu < 1) EXPECT_LT(slipped, 60) << "mu " << mu;
#if GX_SIM_HAVE_D2
        for (std::size_t k = 0; k + 2 <= cs.size(); k += 2) check_lanes<batch::D2, 2>(pc, spec, meff, 1e-6, &cs[k], slipped);
        for (std::size_t k = 0; k + 4 <= cs.size(); k += 4) check_lanes<batch::D4, 4>(pc, spec, meff, 1e-6, &cs[k], slipped);
#endif
      }
}

TEST(ForceKernel, RunEqualsRepeatedStepBitForBit) {
  // run(k) fuses the end of each step with the start of the next: it must give exactly the bits
  // of k separate step() calls (frictional pile on the vibrating plate, walls and lid; 1, 2 and 3
  // threads). run() integrates each block of rows right after its forces (the band rows of a
  // thread after the lower threads' force loops), step() in a separate pass after a barrier.
  for (int threads : {1, 2, 3}) {
  auto make = [threads] {
    const Material m = gx::sim::test::table1(0.6, 0.5, 63e6);
    SystemParams sp = gx::sim::test::params(m, 0.1, 9.8);
    sp.threads = threads;
    sp.skin = 2e-5;  // frequent rebuilds (re-sorts) within the short run
    Walls w;
    w.cylinder.radius = 0.004;
    w.bottom.amplitude = 0.0002;
    w.bottom.frequency = 50;
    w.bottom.active = true;
    auto sys = std::make_unique<DemSystem>(sp, w);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    // 5 slightly pressed layers of 3 x 3 (the outer ones touch the cylinder), random velocities.
    int id = 0;
    for (int layer = 0; layer < 5; ++layer)
      for (int ix = -1; ix <= 1; ++ix)
        for (int iy = -1; iy <= 1; ++iy) {
          sys->particles().add(id++, 0.00228 * ix + 1e-5 * u(rng), 0.00228 * iy + 1e-5 * u(rng), 0.00114 + 0.00228 * layer,
                               0.00115, m.density);
          sys->particles().vx.back() = 0.05 * u(rng);
          sys->particles().vz.back() = 0.05 * u(rng);
        }
    sys->walls().lid.present = true;
    sys->walls().lid.mass = 1e-4;
    sys->walls().lid.z = 0.00228 * 5;
    sys->initialise();
    return sys;
  };
  auto a = make(), b = make();
  std::size_t contacts = 0;
  const int chunk_steps = threads == 1 ? 500 : 60;  // threads: one parallel region per step, slow on shared cores
  for (int chunk = 0; chunk < 6; ++chunk) {
    a->run(chunk_steps);
    contacts = std::max(contacts, a->force_stats().contacts);
  }
  for (int s = 0; s < 6 * chunk_steps; ++s) b->step();
  auto va = a->particles().double_arrays(), vb = b->particles().double_arrays();
  for (std::size_t k = 0; k < va.size(); ++k) ASSERT_EQ(*va[k], *vb[k]) << "array " << k;
  EXPECT_EQ(a->history().pair_xi, b->history().pair_xi);
  EXPECT_EQ(a->history().wall_xi, b->history().wall_xi);
  EXPECT_EQ(a->walls().lid.z, b->walls().lid.z);
  EXPECT_GT(a->list().builds(), 1u);  // rebuilds (re-sorts) happened in between
  EXPECT_GT(contacts, 10u);
  }
}

TEST(ForceKernel, InnerListGivesTheSameBitsAsTheFullList) {
  // The inner list (dem_system.hpp) only skips pairs and wall rows that cannot touch before its
  // displacement bound runs out: with it and without it (inner_list_steps = 0) a run must give
  // the same bits. A vibrated frictional bed with walls and lid (pairs and rows enter and leave
  // the inner list), soft and stiff, 1 and 2 threads.
  for (const double stiffness : {63e6, 63e9})
    for (int threads : {1, 2}) {
      auto make = [&](int inner_steps) {
        const Material m = gx::sim::test::table1(0.6, 0.5, stiffness);
        SystemParams sp = gx::sim::test::params(m, 0.1, 9.8);
        sp.threads = threads;
        sp.skin = 2.3e-4;
        sp.inner_list_steps = inner_steps;
        Walls w;
        w.cylinder.radius = 0.006;
        w.bottom.amplitude = 0.00023;
        w.bottom.frequency = 50;
        w.bottom.active = true;
        auto sys = std::make_unique<DemSystem>(sp, w);
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> u(-1, 1);
        // A just-touching stack of 4 layers of 19 spheres (overlaps 2e-6 d) with random
        // velocities: it collapses, is shaken and bounces on the plate during the run.
        int id = 0;
        const double d = 0.0023 * (1 - 2e-6);
        for (int layer = 0; layer < 4; ++layer)
          for (int ix = -2; ix <= 2; ++ix)
            for (int iy = -2; iy <= 2; ++iy) {
              const double x = d * (ix + 0.5 * (iy & 1)), y = d * 0.8660254037844386 * iy;
              if (x * x + y * y > 0.0045 * 0.0045) continue;
              sys->particles().add(id++, x, y, 0.00115 * (1 - 2e-6) + d * layer, 0.00115, m.density);
              sys->particles().vx.back() = 0.01 * u(rng);
              sys->particles().vy.back() = 0.01 * u(rng);
              sys->particles().vz.back() = 0.01 * u(rng);
            }
        sys->walls().lid.present = true;
        sys->walls().lid.mass = 1e-3;
        sys->walls().lid.z = 0.00115 + d * 3 + 0.0013;
        sys->initialise();
        return sys;
      };
      auto a = make(20), b = make(0);
      // 1 thread: 1 period soft, 8000 steps (~0.9 ms) stiff; 2 threads: one parallel region per
      // step, slow on shared cores, so 1200 steps.
      const long long steps = threads == 2 ? 1200
                              : stiffness < 1e9 ? static_cast<long long>(std::llround(0.02 / a->params().dt))
                                                : 8000;
      const int chunks = 8;
      std::size_t contacts = a->force_stats().contacts;
      for (int c = 0; c < chunks; ++c) {
        a->run(steps / chunks);
        b->run(steps / chunks);
        contacts = std::max(contacts, a->force_stats().contacts);
      }
      auto va = a->particles().double_arrays(), vb = b->particles().double_arrays();
      for (std::size_t k = 0; k < va.size(); ++k) ASSERT_EQ(*va[k], *vb[k]) << "array " << k << " E " << stiffness;
      EXPECT_EQ(a->history().pair_xi, b->history().pair_xi);
      EXPECT_EQ(a->history().wall_xi, b->history().wall_xi);
      EXPECT_EQ(a->walls().lid.z, b->walls().lid.z);
      EXPECT_EQ(a->force_stats().contacts, b->force_stats().contacts);
      EXPECT_GT(contacts, 20u);
      EXPECT_EQ(b->inner_builds() + b->inner_uses(), 0);
      // The inner list was built many times and used for most steps.
      EXPECT_GT(a->inner_builds(), 10) << "E " << stiffness;
      EXPECT_GT(a->inner_uses(), 5 * a->inner_builds()) << "E " << stiffness;
    }
}

TEST(ForceKernel, TwoThreadPartitionFollowsTheContacts) {
  // Contacts only in the lower half of the rows (a pressed bed under a layer of spheres that do
  // not touch): the force-loop partition must move so that both threads get about the same
  // number of contacts, not the same number of rows.
  const Material m = gx::sim::test::table1(0.6, 0.5, 63e6);
  SystemParams sp = gx::sim::test::params(m, 0.1, 0.0);
  sp.threads = 2;
  sp.skin = 2.3e-4;
  Walls w;
  w.cylinder.radius = 0.02;
  DemSystem sys(sp, w);
  const double d = 0.0023;
  int id = 0;
  for (int layer = 0; layer < 6; ++layer) {
    const bool bed = layer < 3;
    const double pitch = bed ? d * (1 - 1e-5) : 1.5 * d;  // pressed bed / far apart above it
    const double z = 0.00115 + (bed ? layer * pitch : 3 * d + (layer - 3) * pitch);
    for (int ix = -5; ix <= 5; ++ix)
      for (int iy = -5; iy <= 5; ++iy) {
        const double x = pitch * (ix + 0.5 * (iy & 1)), y = pitch * 0.8660254037844386 * iy;
        if (x * x + y * y > 0.012 * 0.012) continue;
        sys.particles().add(id++, x, y, z, 0.00115, m.density);
      }
  }
  sys.initialise();
  sys.run(130);  // rebalanced at steps 64 and 128
  const std::vector<uint32_t>& part = sys.partition_mut();
  ASSERT_EQ(part.size(), 3u);
  const std::size_t n = sys.particles().size();
  EXPECT_EQ(part[2], n);
  // Touching pairs per side of the boundary (rows = the lower index of a pair).
  const auto& p = sys.particles();
  const auto& start = sys.list().start();
  const auto& nbr = sys.list().neighbours();
  std::size_t lower = 0, upper = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const uint32_t j = nbr[k];
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      const double rs = p.radius[i] + p.radius[j];
      if (dx * dx + dy * dy + dz * dz < rs * rs) (i < part[1] ? lower : upper) += 1;
    }
  ASSERT_GT(lower + upper, 500u);
  EXPECT_LT(part[1], n / 2) << "rows split evenly although the contacts are in the lower half";
  EXPECT_GT(static_cast<double>(upper), 0.6 * static_cast<double>(lower));
  EXPECT_GT(static_cast<double>(lower), 0.6 * static_cast<double>(upper));
}
