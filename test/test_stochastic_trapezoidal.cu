// StochasticTrapezoidal (Integrator/StochasticTrapezoidal.h), the predictor–corrector of
// RigidMultiblobsWall's Update_Bodies_Trap without lubrication:
//  (a) deterministic: with a position-independent mobility (OpenRPYMobility, one sphere) and a
//      constant force one step is dt·M·F; with rotations (DP-FCM, torque on a sphere above a wall)
//      the step is the trapezoidal mean of [U; Ω] at q and at the predictor q*, orientations by
//      quaternions;
//  (b) the deterministic part is second order (measured by Richardson differences on a pair of
//      RPY spheres driven past each other), against Euler's first order (BrownianHydrodynamics);
//  (c) a predictor position below the wall is rejected: InvalidArgument naming the particle and
//      its z, configuration and step count restored;
//  (d) statistics, DP-FCM: the equilibrium height distribution of spheres above a bottom wall
//      under gravity and wall repulsion is Boltzmann's, exp(−U(z)/kT) (mean and variance of z);
//      the prediction without the drift kT ∇·M (density ∝ exp(−U/kT)/μ⊥) is shown to be outside
//      the acceptance window, so the test sees the RFD drift.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ErrorTesting.h"
#include "Interactor/dpstokes/DoublyPeriodicFCMMobility.h"
#include "stokesian.h"

using namespace stokesian;

namespace {

constexpr double kPi = 3.14159265358979323846;
using stokesian::testing::messageOf;

// ---- (a) deterministic steps -------------------------------------------------------------------

TEST(StochasticTrapezoidal, OneDeterministicStepIsDtTimesMobilityTimesForce) {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 1);
  const Real3 x0{real(0.5), real(-1), real(2)};
  particles.setPositions({x0});
  particles.setRadii(real(1.5));
  const real eta = 2, dt = real(1e-2);
  const Real3 F{real(0.2), 0, real(-1)};
  StochasticTrapezoidal st(particles, OpenRPYMobility(), {Box::open(), dt, 0, eta});
  st.add(ConstantForce(particles, F));
  st.forwardTime();
  const double mu = 1 / (6 * kPi * eta * 1.5);
  const Real3 r = particles.getPositions()[0];
  EXPECT_NEAR(r.x - x0.x, dt * mu * F.x, 1e-7);
  EXPECT_NEAR(r.y - x0.y, 0, 1e-7);
  EXPECT_NEAR(r.z - x0.z, dt * mu * F.z, 1e-7);
  EXPECT_NEAR(particles.getVelocities()[0].z, mu * F.z, 1e-6);  // the step's mean velocity
  EXPECT_EQ(st.state().step, 1);
  EXPECT_NEAR(st.state().time, dt, 1e-9);
}

TEST(StochasticTrapezoidal, RotationsFollowTheTrapezoidalMeanOfUAndOmega) {
  // One sphere at z = 2 above a wall, a torque about ŷ: it rolls along +x (Ω_y, U_x ∝ μ^tr), and
  // a downward force moves it by 0.2 a in the step, so M(q*) differs from M(q).
  // Expected: Δr = dt (U(q) + U(q*))/2, orientation = exp(dt (Ω(q) + Ω(q*))/2), q* = q + dt U(q),
  // with [U; Ω] from the same solver's apply() at q and q*.
  const Box box = Box::periodicXY(12, 12).bottomWall(0);
  DoublyPeriodicFCMMobility::Parameters mp;
  mp.torques = true;
  mp.support = 5;
  const Real3 x0{real(0.3), real(0.2), real(2)}, tau{real(0.3), real(1), 0};
  const Real3 F{0, 0, real(-4)};
  const real dt = real(2);
  // The reference solver is configured at q and then at q*, as the integrator's is (DP-FCM keeps
  // the grid built at q while the kernels fit, so both see the same discretisation).
  System refSystem{System::Parameters{3, 0, "warning"}};
  ParticleData refParticles(refSystem, 1);
  refParticles.setRadii(1);
  SimulationState refState;
  refState.box = box;
  DoublyPeriodicFCMMobility reference(mp);
  const auto velocities = [&](Real3 x, Real3& U, Real3& W) {
    refParticles.setPositions({x});
    reference.setConfiguration(refParticles, refState);
    DeviceBuffer<Real3> f(std::vector<Real3>{F}), t(std::vector<Real3>{tau}), u, w;
    reference.apply(f, &t, u, &w);
    U = u.toHost()[0];
    W = w.toHost()[0];
  };
  Real3 U0, W0, U1, W1;
  velocities(x0, U0, W0);
  const Real3 xs = x0 + dt * U0;
  velocities(xs, U1, W1);
  const Real3 dr = real(0.5) * dt * (U0 + U1), phi = real(0.5) * dt * (W0 + W1);

  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 1);
  particles.setPositions({x0});
  particles.setRadii(1);
  StochasticTrapezoidal st(particles, DoublyPeriodicFCMMobility(mp), {box, dt, 0, 1});
  st.add(ConstantForce(particles, F));
  st.add(ConstantTorque(particles, tau));
  st.forwardTime();
  const Real3 r = particles.getPositions()[0];
  const Quaternion q = particles.getOrientations()[0], want = normalized(rotationQuaternion(phi));
  std::printf("[ TRAP     ] rolling: dr = (%.4e, %.4e, %.4e), expected (%.4e, %.4e, %.4e); dt Omega = (%.4e, %.4e, %.4e), "
              "Omega(q*) - Omega(q) = %.1e\n",
              r.x - x0.x, r.y - x0.y, r.z - x0.z, dr.x, dr.y, dr.z, phi.x, phi.y, phi.z, norm(W1 - W0));
  EXPECT_GT(dr.x, 0);  // rolling sign (torque about +ŷ: +x)
  EXPECT_GT(std::fabs(U1.z - U0.z), 1e-2 * std::fabs(U0.z));  // q* differs from q: the average matters
  for (int c = 0; c < 3; ++c) EXPECT_NEAR((&r.x)[c] - (&x0.x)[c], (&dr.x)[c], 2e-6) << c;
  EXPECT_NEAR(q.w, want.w, 2e-6);
  EXPECT_NEAR(q.x, want.x, 2e-6);
  EXPECT_NEAR(q.y, want.y, 2e-6);
  EXPECT_NEAR(q.z, want.z, 2e-6);
  const Real3 w = particles.getAngularVelocities()[0];
  EXPECT_NEAR(w.y, real(0.5) * (W0.y + W1.y), 1e-6);
}

// ---- (b) order of the deterministic part --------------------------------------------------------

// Two RPY spheres (a = 1, η = 1) pushed toward each other by opposite constant forces with a
// transverse component: the relative motion follows the separation-dependent pair mobility.
template <class Integrator_>
std::vector<Real3> drivenPair(int steps, double T) {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 2);
  particles.setPositions({{real(-2.5), real(-0.6), 0}, {real(2.5), real(0.6), real(0.3)}});
  particles.setRadii(1);
  particles.setTypes({0, 1});
  Integrator_ integrator(particles, OpenRPYMobility(), {Box::open(), real(T / steps), 0, 1});
  integrator.add(ConstantForce(particles, {{real(40), real(10), 0}, {real(-40), real(-10), 0}}));
  for (int s = 0; s < steps; ++s) integrator.forwardTime();
  return particles.getPositions();
}

double distance(const std::vector<Real3>& a, const std::vector<Real3>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += double(norm2(a[i] - b[i]));
  return std::sqrt(s);
}

TEST(StochasticTrapezoidal, DeterministicPartIsSecondOrderAgainstEulersFirst) {
  // Richardson: with q_n the result of n steps over [0, T], e_n = |q_n − q_2n| ~ C dt^p, so the
  // order is log2(e_n / e_2n). The centre distance falls from 5.15 to 2.51 radii over [0, T], where
  // the pair mobility changes fastest.
  const double T = 1;
  const int ns[4] = {8, 16, 32, 64};
  std::vector<Real3> trap[4], euler[4];
  for (int k = 0; k < 4; ++k) {
    trap[k] = drivenPair<StochasticTrapezoidal>(ns[k], T);
    euler[k] = drivenPair<BrownianHydrodynamics>(ns[k], T);
  }
  std::printf("[ TRAP     ] final positions (n = 64): (%.4f, %.4f, %.4f), (%.4f, %.4f, %.4f)\n", trap[3][0].x, trap[3][0].y,
              trap[3][0].z, trap[3][1].x, trap[3][1].y, trap[3][1].z);
  for (int k = 0; k + 2 < 4; ++k) {
    const double et0 = distance(trap[k], trap[k + 1]), et1 = distance(trap[k + 1], trap[k + 2]);
    const double ee0 = distance(euler[k], euler[k + 1]), ee1 = distance(euler[k + 1], euler[k + 2]);
    const double pt = std::log2(et0 / et1), pe = std::log2(ee0 / ee1);
    std::printf("[ TRAP     ] n = %d, %d, %d: trapezoidal |dq| %.3e, %.3e, order %.3f; Euler |dq| %.3e, %.3e, order %.3f\n",
                ns[k], ns[k + 1], ns[k + 2], et0, et1, pt, ee0, ee1, pe);
    EXPECT_GT(pt, 1.8) << "n " << ns[k];
    EXPECT_LT(pt, 2.3) << "n " << ns[k];
    EXPECT_GT(pe, 0.8) << "n " << ns[k];
    EXPECT_LT(pe, 1.25) << "n " << ns[k];
    EXPECT_LT(et1, 0.2 * ee1);  // and far more accurate at the same dt
  }
}

// ---- (c) walls ----------------------------------------------------------------------------------

TEST(StochasticTrapezoidal, RejectsAPredictorBelowTheWallNamingTheParticle) {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 2);
  const std::vector<Real3> x0{{0, 0, real(2)}, {real(5), real(1), real(0.2)}};
  particles.setPositions(x0);
  particles.setRadii(1);
  particles.setTypes({0, 1});
  const Box box = Box::periodicXY(12, 12).bottomWall(0);
  DoublyPeriodicFCMMobility::Parameters mp;
  mp.support = 4;
  StochasticTrapezoidal st(particles, DoublyPeriodicFCMMobility(mp), {box, real(1), 0, 1});
  st.add(ConstantForce(particles, {{0, 0, 0}, {0, 0, real(-1e4)}}));
  const std::string m = messageOf([&] { st.forwardTime(); });
  for (const char* piece : {"StochasticTrapezoidal", "step 0", "predictor", "particle 1", "below the bottom wall"})
    EXPECT_NE(m.find(piece), std::string::npos) << "'" << piece << "' not in: " << m;
  std::printf("[ TRAP     ] %s\n", m.c_str());
  EXPECT_EQ(st.state().step, 0);
  const std::vector<Real3> r = particles.getPositions();
  for (int i = 0; i < 2; ++i) EXPECT_EQ(r[i].z, x0[i].z) << i;
  // A well-posed step afterwards works (the integrator is left usable).
  st.setTimeStep(real(1e-3));
  st.forwardTime();
  EXPECT_EQ(st.state().step, 1);
  EXPECT_LT(particles.getPositions()[1].z, x0[1].z);
}

// ---- (d) equilibrium above a wall (DP-FCM) ------------------------------------------------------

struct HeightModel {
  double weight, strength, range;  // mg, ε, b (a = 1, kT = 1)
  // U'(z) = mg − (wall force): zero mean under Boltzmann (∫ U' e^{−U} dz = 0, boundary terms vanish).
  double dU(double z) const {
    const double h = z - 1;
    return weight - (h >= 0 ? strength / range * std::exp(-h / range) : strength / range);
  }
  double U(double z) const {
    const double h = z - 1;
    return weight * z + (h >= 0 ? strength * std::exp(-h / range) : strength * (1 - h / range));
  }
};

// E[f(z)] under the density ∝ exp(−U(z)) g(z) on [0, 12] (trapezoid rule, 24000 intervals).
template <class G, class F>
double expectation(const HeightModel& m, G g, F f) {
  const int n = 24000;
  const double z1 = 12, dz = z1 / n;
  double umin = 1e300;
  for (int k = 0; k <= n; ++k) umin = std::min(umin, m.U(k * dz));
  double s0 = 0, s1 = 0;
  for (int k = 0; k <= n; ++k) {
    const double z = k * dz, w = (k == 0 || k == n ? 0.5 : 1) * std::exp(-(m.U(z) - umin)) * g(z);
    s0 += w;
    s1 += w * f(z);
  }
  return s1 / s0;
}
template <class G>
void moments(const HeightModel& m, G g, double& mean, double& variance) {
  mean = expectation(m, g, [](double z) { return z; });
  variance = expectation(m, g, [&](double z) { return (z - mean) * (z - mean); });
}

TEST(StochasticTrapezoidal, EquilibriumHeightsAboveAWallAreBoltzmannWithTheRfdDrift) {
  // 25 spheres (a = 1, kT = 1, η = 1) on a 5 × 5 lattice of spacing 3 in a 15 × 15 DP box above a
  // bottom wall (DP-FCM, m = 4), gravity mg = 4 (gravitational height 0.25 a) and WallRepulsion
  // ε = 4 kT, b = 0.25 a, no pair potential: the equilibrium density is Π_i exp(−U(z_i)/kT)
  // whatever the hydrodynamic coupling, so every z_i has the one-particle Boltzmann marginal
  // (z_B = 1.487, σ_B = 0.324). Heights start sampled from it (inverse CDF): no burn-in. dt = 0.5:
  // the wall/gravity relaxation time b/(μ⊥ mg) ≈ 3 near the equilibrium height.
  // Without the drift the stationary density would be ∝ exp(−U/kT)/μ⊥(z) (the zero-flux solution
  // of the no-drift Fokker–Planck equation), computed below from DP-FCM's own μ⊥(z): <z> lower by
  // 0.069 (0.21 σ_B) and <U'> = −<μ'/μ> = −0.86 instead of 0; both must lie outside the window.
  // Statistics: 1200 steps; batch means over (particle, block of 100 steps = 50 time units, ≳ 10
  // correlation times), 25 × 12 = 300 batches; the SE is also taken from the 12 time blocks of the
  // particle average (which includes the hydrodynamic correlation between particles): |<z> − z_B|
  // < 4.5 SE + 0.01 for both SEs, <(z − z_B)²> within 4.5 SE + 8% of σ_B², |<U'>| < 4.5 SE + 0.15.
  // The allowances are the scheme's time-step bias, measured (same seeds and lattice, 3200 steps): at
  // dt = 0.5 <z> − z_B = +0.013 ± 0.006, <(z − z_B)²>/σ_B² − 1 = +6% ± 4%, <U'> = +0.11 ± 0.06; at
  // dt = 0.25 (6400 steps): +0.009 ± 0.006, +4% ± 4%, +0.09 ± 0.06 (consistent with Boltzmann at
  // 1.5–2.2 SE, any time-step bias ≲ 0.013 = 0.04 σ_B in <z>).
  const HeightModel model{4, 4, 0.25};
  double zB, varB;
  moments(model, [](double) { return 1.0; }, zB, varB);
  const double sdB = std::sqrt(varB);

  const int side = 5, n = side * side, steps = 1200, block = 100;
  const double L = 15, spacing = L / side;
  // Inverse-CDF samples of the Boltzmann marginal.
  std::vector<Real3> x;
  {
    std::vector<double> zs, cdf;
    const int m = 24000;
    double acc = 0, umin = 1e300;
    for (int k = 0; k <= m; ++k) umin = std::min(umin, model.U(12.0 * k / m));
    for (int k = 0; k <= m; ++k) {
      zs.push_back(12.0 * k / m);
      acc += std::exp(-(model.U(zs.back()) - umin));
      cdf.push_back(acc);
    }
    std::mt19937 gen(2024);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < n; ++i) {
      const double target = u(gen) * acc;
      const std::size_t k = std::size_t(std::lower_bound(cdf.begin(), cdf.end(), target) - cdf.begin());
      x.push_back({real(-L / 2 + spacing * (0.5 + i % side)), real(-L / 2 + spacing * (0.5 + i / side)), real(zs[k])});
    }
  }
  const Box box = Box::periodicXY(real(L), real(L)).bottomWall(0);
  DoublyPeriodicFCMMobility::Parameters mp;
  mp.support = 4;

  // The no-drift prediction from DP-FCM's μ⊥(z) (one sphere, same box), linear interpolation.
  std::vector<double> zt, mt;
  for (double z = 0.8; z <= 4.01; z += 0.2) {
    System system{System::Parameters{3, 0, "warning"}};
    ParticleData particles(system, 1);
    particles.setPositions({{0, 0, real(z)}});
    particles.setRadii(1);
    SimulationState state;
    state.box = box;
    DoublyPeriodicFCMMobility m(mp);
    m.setConfiguration(particles, state);
    DeviceBuffer<Real3> f(std::vector<Real3>{{0, 0, 1}}), u;
    m.apply(f, nullptr, u, nullptr);
    zt.push_back(z);
    mt.push_back(u.toHost()[0].z);
  }
  const auto muPerp = [&](double z) {
    if (z <= zt.front()) return mt.front();
    if (z >= zt.back()) return mt.back();
    const std::size_t k = std::size_t((z - zt.front()) / 0.2);
    const double t = (z - zt[k]) / (zt[k + 1] - zt[k]);
    return (1 - t) * mt[k] + t * mt[k + 1];
  };
  double zNoDrift, varNoDrift;
  moments(model, [&](double z) { return 1 / muPerp(z); }, zNoDrift, varNoDrift);

  System system{System::Parameters{17, 0, "warning"}};
  ParticleData particles(system, n);
  particles.setPositions(x);
  particles.setRadii(1);
  StochasticTrapezoidal st(particles, DoublyPeriodicFCMMobility(mp), {box, real(0.5), 1, 1});
  st.add(ConstantForce(particles, Real3{0, 0, real(-model.weight)}));
  WallRepulsion::Parameters wp;
  wp.strength = real(model.strength);
  wp.range = real(model.range);
  st.add(WallRepulsion(particles, wp));
  const int blocks = steps / block;
  std::vector<double> sum1(std::size_t(n) * blocks, 0), sum2(std::size_t(n) * blocks, 0), sum3(std::size_t(n) * blocks, 0);
  for (int s = 0; s < steps; ++s) {
    st.forwardTime();
    const std::vector<Real3> r = particles.getPositions();
    for (int i = 0; i < n; ++i) {
      const double z = r[i].z;
      sum1[std::size_t(i) * blocks + s / block] += z / block;
      sum2[std::size_t(i) * blocks + s / block] += (z - zB) * (z - zB) / block;
      sum3[std::size_t(i) * blocks + s / block] += model.dU(z) / block;
    }
  }
  const auto meanAndError = [](const std::vector<double>& v, double& mean, double& se) {
    mean = 0;
    for (double a : v) mean += a / double(v.size());
    double var = 0;
    for (double a : v) var += (a - mean) * (a - mean) / double(v.size() - 1);
    se = std::sqrt(var / double(v.size()));
  };
  double zMean, zSe, vMean, vSe, fMean, fSe;
  meanAndError(sum1, zMean, zSe);
  meanAndError(sum2, vMean, vSe);
  meanAndError(sum3, fMean, fSe);
  // <U'> = 0 under Boltzmann; of the no-drift density: −<μ'/μ> there (integration by parts).
  const double fB = expectation(model, [](double) { return 1.0; }, [&](double z) { return model.dU(z); });
  const double fNoDrift = expectation(model, [&](double z) { return 1 / muPerp(z); }, [&](double z) { return model.dU(z); });
  // The SE from the time blocks of the particle average (no independence across particles assumed).
  std::vector<double> timeBlocks(std::size_t(blocks), 0);
  for (int i = 0; i < n; ++i)
    for (int b = 0; b < blocks; ++b) timeBlocks[std::size_t(b)] += sum1[std::size_t(i) * blocks + b] / n;
  double zMeanT, zSeT;
  meanAndError(timeBlocks, zMeanT, zSeT);
  std::printf("[ TRAP     ] heights: Boltzmann <z> = %.4f, sd %.4f; measured <z> = %.4f +- %.4f (time-block SE %.4f), "
              "<(z - zB)^2> = %.4f +- %.4f (Boltzmann %.4f); without the drift: <z> = %.4f (%.1f SE away), sd %.4f; "
              "mu_perp(1.2)/mu0 = %.3f, mu_perp(3)/mu0 = %.3f\n",
              zB, sdB, zMean, zSe, zSeT, vMean, vSe, varB, zNoDrift, std::fabs(zNoDrift - zB) / zSe, std::sqrt(varNoDrift),
              muPerp(1.2) * 6 * kPi, muPerp(3) * 6 * kPi);
  std::printf("[ TRAP     ] mean force <U'(z)> = %.4f +- %.4f (Boltzmann %.1e; without the drift %.4f, %.1f SE away)\n", fMean,
              fSe, fB, fNoDrift, std::fabs(fNoDrift - fB) / fSe);
  EXPECT_LT(std::fabs(zMean - zB), 4.5 * zSe + 0.01);
  EXPECT_LT(std::fabs(zMean - zB), 4.5 * zSeT + 0.01);
  EXPECT_LT(std::fabs(vMean - varB), 4.5 * vSe + 0.08 * varB);
  EXPECT_LT(std::fabs(fMean - fB), 4.5 * fSe + 0.15);
  // The test can tell: the no-drift equilibrium lies outside the windows.
  EXPECT_GT(std::fabs(zNoDrift - zB), 4.5 * std::max(zSe, zSeT) + 0.01);
  EXPECT_GT(std::fabs(fNoDrift - fB), 1.5 * (4.5 * fSe + 0.15));
}

}  // namespace
