// Benchmark of SEASD and SEASD-nf time steps (issue: "wall time of 100 steps at Pe = 1, φ = 0.45,
// λ = 2, y₂ = 0.5 for N = 100 … 10⁵, with iteration counts"; Wang & Brady 2016 Sec. 5.3, Fig. 7).
//   benchmark_seasd [--min-n 100] [--max-n 100000] [--steps 100] [--model both|full|nf]
//                   [--tolerance 1e-3] [--max-seconds 120] [--inner default|jacobi|ic0|ic0-multicolour]
//                   [--inner-tolerance relaxed|fixed] [--transfers warp|portable] [--seed K]
// --inner picks the preconditioner of the near-field solves (StokesianDynamicsSolver.h: block-Jacobi
// IC0 after RCM, or IC0 in a multicolour order; default: the backend's default); --inner-tolerance fixed turns the relaxed inner
// tolerance off (StokesianDynamicsSolver::Parameters::relaxInnerTolerance); --transfers portable the
// far field's warp-per-particle spreading and gathering on CUDA (SpectralEwaldFTS::Parameters::warpTransfers).
// N runs over 100, 300, 1000, 3000, … within [--min-n, --max-n], both models at each size; a model
// drops out once one of its runs takes longer than --max-seconds (larger sizes would take longer).
// Set-up as in examples/seasd_shear (units a₁ = kT = 1, η = 1/6π; δ = 5e-4 hard cores, steep repulsion),
// Δt = 1e-3, time per step measured after one warm-up step. One JSON line per (N, model).
#include <stokesian.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>


using namespace stokesian;

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions(
      {"--min-n", "--max-n", "--steps", "--model", "--tolerance", "--max-seconds", "--inner", "--inner-tolerance", "--transfers"});
  const std::string transfers = system.option("--transfers", "warp", {"warp", "portable"});
  const std::string inner = system.option("--inner", "default", {"default", "jacobi", "ic0", "ic0-multicolour"});
  const std::string innerTolerance = system.option("--inner-tolerance", "relaxed", {"relaxed", "fixed"});
  const long minN = system.option("--min-n", 100L), maxN = system.option("--max-n", 100000L);
  const int steps = system.option("--steps", 100);
  const std::string which = system.option("--model", "both", {"both", "full", "nf"});
  const double tolerance = system.option("--tolerance", 1e-3);
  const double maxSeconds = system.option("--max-seconds", 120.0);
  require(minN > 0 && maxN >= minN, "benchmark_seasd: need 0 < --min-n <= --max-n, got ", minN, ", ", maxN);
  require(steps > 0, "benchmark_seasd: --steps must be positive, got ", steps);
  const double phi = 0.45, lambda = 2, y2 = 0.5, peclet = 1, delta = 5e-4;
  const real kT = 1, eta = real(1 / (6 * M_PI)), dt = real(1e-3);

  std::vector<std::string> models;
  if (which != "nf") models.push_back("full");
  if (which != "full") models.push_back("nf");
  std::vector<bool> stopped(models.size(), false);
  for (long requested : {100L, 300L, 1000L, 3000L, 10000L, 30000L, 100000L, 300000L, 1000000L}) {
    if (requested < minN || requested > maxN) continue;
    for (std::size_t m = 0; m < models.size(); ++m) {
      if (stopped[m]) continue;
      const std::string& model = models[m];
      // Beyond 3000 spheres, copies of a 3000-sphere cell (randomHardSpheres at φ = 0.45 takes
      // minutes for 10⁴ spheres; N within 0.1% of the request).
      const TiledSuspension tiled = tiledBidisperseHardSpheres(int(requested), phi, lambda, y2, system.seed(),
                                                               /*monteCarloSweeps=*/300, 1 / (1 - delta));
      const BidisperseSuspension& suspension = tiled.suspension;
      const long n = long(tiled.positions.size());
      ParticleData particles(system, int(n));
      particles.setRadii(suspension.radii);
      particles.setTypes(suspension.types);
      particles.setPositions(tiled.positions);
      SpectralEwaldFTS::Parameters far;
      far.tolerance = tolerance;
      far.warpTransfers = transfers == "warp";
      StokesianDynamics::Parameters p;
      p.box = Box::periodic(suspension.boxLength).sheared(0);
      p.timeStep = dt, p.temperature = kT, p.viscosity = eta, p.shearRate = real(peclet);
      p.brownian = model == "nf" ? StokesianDynamics::BrownianModel::meanField : StokesianDynamics::BrownianModel::full;
      p.solver.tolerance = tolerance;
      using Inner = StokesianDynamicsSolver::InnerPreconditioner;
      if (inner != "default")
        p.solver.innerPreconditioner = inner == "ic0"               ? Inner::incompleteCholesky
                                       : inner == "ic0-multicolour" ? Inner::incompleteCholeskyMulticolour
                                                                    : Inner::blockJacobi;
      p.solver.relaxInnerTolerance = innerTolerance == "relaxed";
      p.excludedVolume = delta;
      // Small boxes: the lubrication cutoff lowered to what fits (examples/seasd_shear).
      const double aMax = lambda, skin = 0.1 * aMax;
      p.nearField.list.skin = real(skin);
      p.nearField.tables.cutoff =
          std::min(4.0, 0.999 * NearFieldResistance::largestFittingCutoff(p.box, aMax, skin));
      auto farField = std::make_shared<SpectralEwaldFTS>(far);
      StokesianDynamics sd(particles, farField, p);
      sd.forwardTime();  // warm-up: plans, lists, Krylov bases
      long outer = 0, inner = 0, noise = 0;
      Timer timer(system.stream());
      for (int s = 0; s < steps; ++s) {
        sd.forwardTime();
        const StokesianDynamics::StepReport& r = sd.lastStep();
        outer += r.deterministic.outerIterations + r.brownianStart.outerIterations + r.brownianMidpoint.outerIterations;
        inner += r.deterministic.innerIterations + r.brownianStart.innerIterations + r.brownianMidpoint.innerIterations;
        noise += r.farFieldNoise.matvecs;
      }
      const double seconds = timer.seconds();
      const SpectralEwaldFTS::Chosen& c = farField->chosen();
      std::printf("{\"what\": \"seasd_step\", \"model\": \"%s\", \"N\": %d, \"phi\": %g, \"lambda\": %g, \"y2\": %g, "
                  "\"Pe\": %g, \"tolerance\": %g, \"inner_preconditioner\": \"%s\", \"inner_tolerance\": \"%s\", \"transfers\": \"%s\", \"steps\": %d, \"time_per_step_s\": %.6g, \"time_per_step_per_particle_s\": "
                  "%.4g, \"outer_iterations_per_step\": %.4g, \"inner_iterations_per_step\": %.4g, "
                  "\"far_field_noise_matvecs_per_step\": %.4g, \"lubrication_cutoff_s\": %.4g, \"grid\": %d, \"support\": %d, \"xi\": %.5g, \"r_cut\": %.5g, "
                  "\"device\": \"%s\"}\n",
                  model.c_str(), int(n), phi, lambda, y2, peclet, tolerance,
                  p.solver.innerPreconditioner == Inner::incompleteCholesky               ? "ic0"
                  : p.solver.innerPreconditioner == Inner::incompleteCholeskyMulticolour ? "ic0-multicolour"
                                                                                           : "jacobi",
                  innerTolerance.c_str(), backendIsCuda ? transfers.c_str() : "portable", steps, seconds / steps, seconds / steps / n,
                  double(outer) / steps, double(inner) / steps, double(noise) / steps, p.nearField.tables.cutoff, c.grid, c.support, c.xi, c.rCut,
                  system.deviceName().c_str());
      std::fflush(stdout);
      stopped[m] = seconds > maxSeconds;
    }
  }
}
