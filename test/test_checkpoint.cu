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

}  // namespace

TEST(Checkpoint, ResumedBrownianRunContinuesTheUninterruptedOne) {
  const int half = 40;
  const std::string file = temporaryFile("bd.checkpoint");
  ShearedBrownianRun uninterrupted;
  uninterrupted.run(half);
  saveCheckpoint(file, uninterrupted.particles, uninterrupted.bd);
  uninterrupted.run(half);

  ShearedBrownianRun resumed;
  loadCheckpoint(file, resumed.particles, resumed.bd);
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
                                      std::abs(double(q1[i].x) - q2[i].x), std::abs(double(q1[i].z) - q2[i].z)});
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
// and hard cores: neighbour lists, the near-field factorisation and solver start vectors are
// rebuilt by the resumed run, so it agrees to the solver tolerance, not to rounding.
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
  saveCheckpoint(file, uninterrupted.particles, uninterrupted.sd);
  stress.save(file + ".stress");
  const std::vector<SuspensionStress::Observables> meanAtCheckpoint = stress.mean(), lastAtCheckpoint = stress.last();
  runAndSample(half);
  reloaded.load(file + ".stress");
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
  std::remove((file + ".stress").c_str());

  Run resumed(box, radii, types, start, largeRadius);
  loadCheckpoint(file, resumed.particles, resumed.sd);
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
    expectInvalidArgument([&] { loadCheckpoint(file, other.particles, unsheared); }, "sheared 1");
    std::vector<real> radii = other.particles.getRadii();
    radii[7] = real(1.5);
    other.particles.setRadii(radii);
    expectInvalidArgument([&] { loadCheckpoint(file, other.particles, other.bd); }, "particle 7 has radius 2");
  }
  {  // not a checkpoint; truncated; missing
    ShearedBrownianRun other;
    std::ofstream(file + ".text") << "hello\n";
    expectInvalidArgument([&] { loadCheckpoint(file + ".text", other.particles, other.bd); }, "not a Stokesian checkpoint");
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
