// Checkpoints (io/Checkpoint.h): a run saved after K steps and resumed by a fresh program (new
// System, ParticleData and integrator, set up as the first) must continue as the uninterrupted
// run of 2K steps — same positions, images, orientations, clock and strain, and the same
// Brownian noise (keyed by seed, step and particle). A resume that lost the step count would
// draw other noise: each test checks that this control differs by far more than the tolerance,
// so the comparison can fail. Bad checkpoints are rejected with the mismatching value named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ErrorTesting.h"
#include "stokesian.h"

using namespace stokesian;

namespace {

constexpr bool doublePrecision = sizeof(real) == 8;

template <class F>
void expectInvalidArgument(F&& f, const std::string& mustContain) {
  const std::string message = stokesian::testing::messageOf(f);
  EXPECT_NE(message.find(mustContain), std::string::npos) << message;
}

std::string temporaryFile(const std::string& name) { return ::testing::TempDir() + "stokesian_" + name; }

double largestDifference(const std::vector<Real3>& a, const std::vector<Real3>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max({worst, std::abs(double(a[i].x) - b[i].x), std::abs(double(a[i].y) - b[i].y),
                      std::abs(double(a[i].z) - b[i].z)});
  return worst;
}

// Free Brownian spheres of two radii in a sheared periodic box: the strain wraps and particles
// cross the faces within the run, so images and the strain must both be restored.
struct ShearedBrownianRun {
  static constexpr int n = 500;
  static constexpr double L = 10, shearRate = 20, dt = 2e-3;  // the strain passes ±1/2 (a wrap) in 25 steps
  System system{System::Parameters{77, 0, "warning"}};
  ParticleData particles{system, n};
  BrownianDynamics bd;
  explicit ShearedBrownianRun()
      : bd((setUp(particles), particles),
           BrownianDynamics::Parameters{{Box::periodic(real(L)).sheared(0), real(dt), 1, 1, real(shearRate)}}) {}
  static void setUp(ParticleData& particles) {
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-L / 2, L / 2);
    std::vector<Real3> r(n);
    std::vector<real> a(n);
    std::vector<int> type(n);
    for (int i = 0; i < n; ++i) {
      r[i] = {real(u(gen)), real(u(gen)), real(u(gen))};
      type[i] = i % 2, a[i] = real(1 + type[i]);
    }
    particles.setRadii(a);
    particles.setTypes(type);
    particles.setPositions(r);
  }
  void run(int steps) {
    for (int k = 0; k < steps; ++k) bd.forwardTime();
  }
  std::vector<Real3> unwrapped() const { return particles.getUnwrappedPositions(bd.state().box); }
};

// One athermal sphere in a sheared periodic box (kT = 0, γ̇ = 1): stress samples with finite
// viscosities and Π^E, and Π^B = NaN (no n kT to divide by).
struct OneShearedSphere {
  System system{System::Parameters{5, 0, "warning"}};
  ParticleData particles{system, 1};
  StokesianDynamics sd;
  static StokesianDynamics::Parameters parameters(double dt) {
    StokesianDynamics::Parameters p;
    p.box = Box::periodic(20).sheared(0), p.timeStep = real(dt), p.temperature = 0, p.viscosity = 1, p.shearRate = 1;
    p.solver.tolerance = doublePrecision ? 1e-8 : 2e-5;
    return p;
  }
  explicit OneShearedSphere(double dt)
      : sd((particles.setRadii(1), particles.setPositions({{0, 0, 0}}), particles),
           std::make_shared<SpectralEwaldFTS>(SpectralEwaldFTS::Parameters{}), parameters(dt)) {}
};

}  // namespace

TEST(Checkpoint, ResumedBrownianRunContinuesTheUninterruptedOne) {
  const int half = 40;
  const std::string file = temporaryFile("bd.checkpoint");
  ShearedBrownianRun uninterrupted;
  uninterrupted.run(half);
  const std::string userData("observables\0with a zero byte", 29);
  saveCheckpoint(file, uninterrupted.particles, uninterrupted.bd, userData);
  const std::vector<Real3> velocitiesAtCheckpoint = uninterrupted.particles.getVelocities();
  uninterrupted.run(half);

  ShearedBrownianRun resumed;
  EXPECT_EQ(loadCheckpoint(file, resumed.particles, resumed.bd), userData);
  EXPECT_EQ(largestDifference(resumed.particles.getVelocities(), velocitiesAtCheckpoint), 0);
  EXPECT_EQ(resumed.bd.state().step, half);
  EXPECT_NEAR(resumed.bd.state().time, half * double(real(ShearedBrownianRun::dt)), 1e-12);
  resumed.run(half);
  EXPECT_EQ(resumed.bd.state().step, uninterrupted.bd.state().step);
  EXPECT_NEAR(resumed.bd.state().time, uninterrupted.bd.state().time, 1e-12);
  EXPECT_EQ(resumed.bd.state().box.strain(), uninterrupted.bd.state().box.strain());
  // The same arithmetic on the same inputs: equal to rounding (the strain is accumulated per step).
  const double tolerance = doublePrecision ? 1e-10 : 1e-4;
  EXPECT_LT(largestDifference(resumed.unwrapped(), uninterrupted.unwrapped()), tolerance);
  EXPECT_LT(largestDifference(resumed.particles.getPositions(), uninterrupted.particles.getPositions()), tolerance);
  std::vector<Quaternion> q1 = resumed.particles.getOrientations(), q2 = uninterrupted.particles.getOrientations();
  double orientationDifference = 0;
  for (int i = 0; i < ShearedBrownianRun::n; ++i)
    orientationDifference = std::max({orientationDifference, std::abs(double(q1[i].w) - q2[i].w),
                                      std::abs(double(q1[i].x) - q2[i].x), std::abs(double(q1[i].y) - q2[i].y),
                                      std::abs(double(q1[i].z) - q2[i].z)});
  EXPECT_LT(orientationDifference, tolerance);

  // Control: the step count lost (positions, time and strain restored): the noise repeats the first half's.
  ShearedBrownianRun wrongClock;
  loadCheckpoint(file, wrongClock.particles, wrongClock.bd);
  wrongClock.bd.resumeAt(0, wrongClock.bd.state().time, wrongClock.bd.state().box.strain());
  wrongClock.run(half);
  EXPECT_GT(largestDifference(wrongClock.unwrapped(), uninterrupted.unwrapped()), 1000 * tolerance);
  std::remove(file.c_str());
}

// SEASD (mean-field Brownian model) under shear with the Spectral Ewald far field, lubrication
// and hard cores: neighbour lists and the near-field factorisation are rebuilt by the resumed
// run, and sums accumulated atomically (on the GPU) have no fixed order, so the bound is the
// solver tolerance, not rounding.
TEST(Checkpoint, ResumedShearedStokesianDynamicsRunContinuesTheUninterruptedOne) {
  const int n = 24, half = 3;
  const double L = 12, largeRadius = 2;  // λ = 2: the mean-field model's tabulated pair (Table 1)
  const std::string file = temporaryFile("sd.checkpoint");
  std::vector<real> radii(n);
  std::vector<int> types(n);
  for (int i = 0; i < n; ++i) types[i] = i % 2, radii[i] = real(types[i] ? largeRadius : 1.0);
  const Box box = Box::periodic(real(L)).sheared(0);
  const std::vector<Real3> start = randomHardSpheres(Box::periodic(real(L)), radii, 3, 200, 1.01);
  struct Run {
    System system{System::Parameters{91, 0, "warning"}};
    ParticleData particles;
    StokesianDynamics sd;
    static StokesianDynamics::Parameters parameters(const Box& box, double aMax) {
      StokesianDynamics::Parameters p;
      p.box = box, p.timeStep = real(2e-3), p.temperature = 1, p.viscosity = real(1 / (6 * pi)), p.shearRate = 10;
      p.brownian = StokesianDynamics::BrownianModel::meanField;
      p.solver.tolerance = doublePrecision ? 1e-8 : 2e-5;
      p.excludedVolume = 5e-3;
      p.nearField.list.skin = real(0.1 * aMax);
      p.nearField.tables.cutoff = std::min(4.0, 0.999 * NearFieldResistance::largestFittingCutoff(box, aMax, 0.1 * aMax));
      return p;
    }
    static SpectralEwaldFTS::Parameters farField() {
      SpectralEwaldFTS::Parameters far;
      far.tolerance = doublePrecision ? 1e-8 : 1e-5;
      return far;
    }
    Run(const Box& box, const std::vector<real>& radii, const std::vector<int>& types, const std::vector<Real3>& r,
        double aMax)
        : particles(system, int(radii.size())),
          sd((particles.setRadii(radii), particles.setTypes(types), particles.setPositions(r), particles),
             std::make_shared<SpectralEwaldFTS>(farField()), parameters(box, aMax)) {}
    void run(int steps) {
      for (int k = 0; k < steps; ++k) sd.forwardTime();
    }
  };
  Run uninterrupted(box, radii, types, start, largeRadius);
  // The rheology samples go with the checkpoint: means from the third step on.
  const double averageAfter = 2.5 * 2e-3;
  SuspensionStress stress(2, averageAfter), reloaded(2, averageAfter);
  std::vector<double> averagedPiB;
  const auto runAndSample = [&](int steps) {
    for (int k = 0; k < steps; ++k) {
      uninterrupted.sd.forwardTime();
      stress.sample(uninterrupted.sd, uninterrupted.particles);
      if (uninterrupted.sd.state().time >= averageAfter) averagedPiB.push_back(stress.last()[0].piB);
    }
  };
  runAndSample(half);
  std::ostringstream samples;
  stress.save(samples);
  saveCheckpoint(file, uninterrupted.particles, uninterrupted.sd, samples.str());
  const std::vector<SuspensionStress::Observables> meanAtCheckpoint = stress.mean(), lastAtCheckpoint = stress.last();
  runAndSample(half);
  Run resumed(box, radii, types, start, largeRadius);
  std::istringstream saved(loadCheckpoint(file, resumed.particles, resumed.sd));
  reloaded.load(saved);
  EXPECT_EQ(reloaded.recorded(), half);
  EXPECT_EQ(reloaded.samples(), 1);  // steps 1, 2 are before averageAfter
  EXPECT_EQ(reloaded.species(), 2);
  EXPECT_EQ(stress.samples(), int(averagedPiB.size()));
  double meanPiB = 0;
  for (double v : averagedPiB) meanPiB += v / averagedPiB.size();
  EXPECT_NEAR(stress.mean()[0].piB, meanPiB, 1e-12 * std::abs(meanPiB));
  for (int g = 0; g < 3; ++g) {  // %.17g text round trip: exact
    EXPECT_EQ(reloaded.mean()[g].etaE, meanAtCheckpoint[g].etaE) << "group " << g;
    EXPECT_EQ(reloaded.mean()[g].piB, meanAtCheckpoint[g].piB) << "group " << g;
    EXPECT_EQ(reloaded.last()[g].n2, lastAtCheckpoint[g].n2) << "group " << g;
  }
  resumed.run(half);
  EXPECT_EQ(resumed.sd.state().step, 2 * half);
  EXPECT_EQ(resumed.sd.state().box.strain(), uninterrupted.sd.state().box.strain());
  const auto positions = [](Run& r) { return r.particles.getUnwrappedPositions(r.sd.state().box); };
  // Velocities agree to the solver tolerance; over 3 steps of dt = 2e-3 the positions to far less.
  const double tolerance = doublePrecision ? 1e-8 : 1e-4;
  EXPECT_LT(largestDifference(positions(resumed), positions(uninterrupted)), tolerance);

  Run wrongClock(box, radii, types, start, largeRadius);
  loadCheckpoint(file, wrongClock.particles, wrongClock.sd);
  wrongClock.sd.resumeAt(1, wrongClock.sd.state().time, wrongClock.sd.state().box.strain());
  wrongClock.run(half);
  EXPECT_GT(largestDifference(positions(wrongClock), positions(uninterrupted)), 100 * tolerance);
  std::remove(file.c_str());
}

TEST(Checkpoint, RejectsAMismatchingRunAndBrokenFiles) {
  const std::string file = temporaryFile("bad.checkpoint");
  ShearedBrownianRun saved;
  saved.run(2);
  saveCheckpoint(file, saved.particles, saved.bd);
  {  // another seed
    System system{System::Parameters{78, 0, "warning"}};
    ParticleData particles(system, ShearedBrownianRun::n);
    ShearedBrownianRun::setUp(particles);
    BrownianDynamics bd(particles, {Box::periodic(real(ShearedBrownianRun::L)).sheared(0), 1e-3f, 1, 1, 1});
    expectInvalidArgument([&] { loadCheckpoint(file, particles, bd); }, "seed 77");
  }
  {  // another particle number
    System system{System::Parameters{77, 0, "warning"}};
    ParticleData particles(system, 10);
    BrownianDynamics bd(particles, {Box::periodic(real(ShearedBrownianRun::L)).sheared(0), 1e-3f, 1, 1, 1});
    expectInvalidArgument([&] { loadCheckpoint(file, particles, bd); }, "holds 500 particles");
  }
  {  // another box, another radius
    ShearedBrownianRun other;
    BrownianDynamics unsheared(other.particles, {Box::periodic(real(ShearedBrownianRun::L)), 1e-3f, 1, 1});
    expectInvalidArgument([&] { loadCheckpoint(file, other.particles, unsheared); },
                          "saved in a box sheared (Lees–Edwards), this run's box is not sheared");
    std::vector<real> radii = other.particles.getRadii();
    radii[7] = real(1.5);
    other.particles.setRadii(radii);
    expectInvalidArgument([&] { loadCheckpoint(file, other.particles, other.bd); }, "particle 7 has radius 2");
  }
  {  // not a checkpoint; truncated; missing
    ShearedBrownianRun other;
    std::ofstream(file + ".text") << "hello\n";
    expectInvalidArgument([&] { loadCheckpoint(file + ".text", other.particles, other.bd); }, "starts with 'hello'");
    std::ifstream whole(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(whole)), std::istreambuf_iterator<char>());
    std::ofstream(file + ".cut", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    expectInvalidArgument([&] { loadCheckpoint(file + ".cut", other.particles, other.bd); }, "truncated");
    expectInvalidArgument([&] { loadCheckpoint(file + ".missing", other.particles, other.bd); }, "cannot open");
    std::remove((file + ".text").c_str());
    std::remove((file + ".cut").c_str());
  }
  std::remove(file.c_str());
}

// The sample format round-trips NaN (Π^B at kT = 0) and numbers exactly, and load() names what
// does not parse.
TEST(Checkpoint, SuspensionStressSamplesRoundTripWithNaN) {
  OneShearedSphere run(1e-2);
  ParticleData& particles = run.particles;
  StokesianDynamics& sd = run.sd;
  SuspensionStress stress(2);
  for (int k = 0; k < 4; ++k) {
    sd.forwardTime();
    stress.sample(sd, particles);
  }
  ASSERT_TRUE(std::isnan(stress.last()[0].piB));  // kT = 0: no n kT to divide by
  std::stringstream file;
  stress.save(file);
  SuspensionStress reloaded(2);
  reloaded.load(file);
  EXPECT_EQ(reloaded.recorded(), 4);
  EXPECT_TRUE(std::isnan(reloaded.mean()[0].piB));
  ASSERT_TRUE(std::isfinite(stress.mean()[0].etaE) && std::isfinite(stress.error()[0].n1));
  EXPECT_EQ(reloaded.mean()[0].etaE, stress.mean()[0].etaE);
  EXPECT_EQ(reloaded.error()[0].n1, stress.error()[0].n1);

  std::istringstream wrongHeader("stokesian-suspension-stress 2 2 0\n");
  expectInvalidArgument([&] { reloaded.load(wrongHeader); }, "read 'stokesian-suspension-stress 2 2 0'");
  std::istringstream badNumber("stokesian-suspension-stress 1 2 1\n0.5 1 2 x3");
  expectInvalidArgument([&] { reloaded.load(badNumber); }, "sample 0 of 1: 'x3' is not a number");
  std::istringstream cut("stokesian-suspension-stress 1 2 2\n0.5 1 2 3");
  expectInvalidArgument([&] { reloaded.load(cut); }, "is not a number");
}

// averageAfter leaves out the earlier samples, and counts a sample whose accumulated time is
// below averageAfter by rounding only (e.g. dt = 0.01 in float sums to 0.99999998 in 100 steps;
// here averageAfter is set 1e-8 relative above the time of the third sample).
TEST(Checkpoint, SuspensionStressAveragesFromAverageAfter) {
  OneShearedSphere run(0.1);
  ParticleData& particles = run.particles;
  StokesianDynamics& sd = run.sd;
  const int steps = 6;
  SuspensionStress all(2), later(2, 3 * double(real(0.1)) * (1 + 1e-8));
  for (int k = 0; k < steps; ++k) {
    sd.forwardTime();
    all.sample(sd, particles);
    later.sample(sd, particles);
  }
  EXPECT_EQ(all.samples(), steps);
  EXPECT_EQ(later.samples(), steps - 2);  // times 0.3, 0.4, 0.5, 0.6
  EXPECT_EQ(later.recorded(), steps);
  EXPECT_NEAR(later.mean()[0].etaE, all.mean()[0].etaE, 1e-3 * std::abs(all.mean()[0].etaE));  // steady: same mean
  SuspensionStress none(2, 100);
  none.sample(sd, particles);
  EXPECT_TRUE(std::isnan(none.mean()[0].etaE));
}
