// SEASD under steady shear: a bidisperse Brownian suspension in a Lees–Edwards box (Wang & Brady,
// J. Comput. Phys. 2016, Sec. 6.3; defaults: φ = 0.45, λ = 2, y₂ = 0.5, N = 200, δ = 5e-4).
//   seasd_shear [--particles 200] [--phi 0.45] [--size-ratio 2] [--large-fraction 0.5]
//               [--peclet 1] [--steps 1000] [--dt 1e-3] [--delta 5e-4] [--model full|nf]
//               [--tolerance 1e-3] [--output-every 10] [--average-after 0] [--seed K]
//               [--checkpoint-every 1000] [--max-seconds 0] [--resume no|yes]
// Units: small radius a₁ = 1, kT = 1, η = 1/(6π), so that d₀ = kT/(6πηa₁) = 1, the diffusive time
// a₁²/d₀ = 1 and Pe = 6πηa₁³γ̇/kT = γ̇ (Eq. (77)). Time is in diffusive units for Pe ≤ 1 and in
// 1/γ̇ above (the paper's scaling): --dt is in those units.
// Excluded volume (Eq. (89)): the spheres' hard cores have radius b = a/(1 − δ), kept apart by the
// Heyes–Melrose overlap correction (StokesianDynamics::Parameters::excludedVolume); no potential.
// Writes seasd_shear_stress.dat (per sample: time, the instantaneous observables of
// SuspensionStress.h and their running means with block-average error bars), seasd_shear_msd.dat
// (the mean-square displacements along y (gradient) and z (vorticity), all and per species, whose
// slopes give the long-time self-diffusivities of Eq. (95), io/MeanSquareDisplacement.h) and seasd_shear.xyz; prints
// one JSON line with the means and error bars at the end. The means leave out samples before
// --average-after (in the units of --dt: strain units for Pe > 1), the start-up transient.
// Long runs (the paper averages over 150 time units) go in pieces: every --checkpoint-every steps,
// after --max-seconds of wall time (0: no limit) and at the end, the run saves
// seasd_shear.checkpoint (io/Checkpoint.h) and its stress samples (seasd_shear_samples.dat), and
// appends the lines since the previous checkpoint to the .dat files. `--resume yes` (same options
// and seed) continues from there to --steps steps in all, so a job killed between checkpoints
// loses only the steps since the last one (the trajectory may repeat those frames).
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
  system.requireOnlyOptions({"--particles", "--phi", "--size-ratio", "--large-fraction", "--peclet", "--steps", "--dt",
                             "--delta", "--model", "--tolerance", "--output-every", "--average-after",
                             "--checkpoint-every", "--max-seconds", "--resume"});
  const int n = system.option("--particles", 200);
  const double phi = system.option("--phi", 0.45);
  const double lambda = system.option("--size-ratio", 2.0);
  const double y2 = system.option("--large-fraction", 0.5);
  const double peclet = system.option("--peclet", 1.0);
  const long steps = system.option("--steps", 1000L);
  const double scaledStep = system.option("--dt", 1e-3);
  const double delta = system.option("--delta", 5e-4);
  const std::string model = system.option("--model", "full", {"full", "nf"});
  const double tolerance = system.option("--tolerance", 1e-3);
  const long every = system.option("--output-every", 10L);
  const double averageAfter = system.option("--average-after", 0.0);
  const long checkpointEvery = system.option("--checkpoint-every", 1000L);
  const double maxSeconds = system.option("--max-seconds", 0.0);
  const bool resume = system.option("--resume", "no", {"no", "yes"}) == "yes";
  require(peclet >= 0 && std::isfinite(peclet), "seasd_shear: --peclet must be >= 0, got ", peclet);
  require(scaledStep > 0, "seasd_shear: --dt must be positive, got ", scaledStep);
  require(delta >= 0 && delta < 0.1, "seasd_shear: --delta must be in [0, 0.1), got ", delta);
  require(steps >= 0 && every > 0, "seasd_shear: --steps must be >= 0 and --output-every > 0");
  require(checkpointEvery > 0 && maxSeconds >= 0, "seasd_shear: --checkpoint-every must be > 0 and --max-seconds >= 0");

  const real kT = 1, eta = real(1 / (6 * M_PI));
  const real shearRate = real(peclet);  // Pe = 6πηa₁³γ̇/kT with these units
  const double timeUnit = peclet > 1 ? 1 / peclet : 1;  // of --dt and --average-after
  const real dt = real(scaledStep * timeUnit);
  const BidisperseSuspension suspension = bidisperseSuspension(n, phi, lambda, y2);
  const double hardCore = 1 / (1 - delta);
  const Box box = Box::periodic(suspension.boxLength).sheared(0);
  ParticleData particles(system, n);
  particles.setRadii(suspension.radii);
  particles.setTypes(suspension.types);
  particles.setPositions(randomHardSpheres(Box::periodic(suspension.boxLength), suspension.radii, system.seed(),
                                           /*monteCarloSweeps=*/1000, hardCore));

  SpectralEwaldFTS::Parameters far;
  far.tolerance = tolerance;
  far.pressure = true;  // the traces of the stresslets: Π^E, Π^B
  StokesianDynamics::Parameters p;
  p.box = box, p.timeStep = dt, p.temperature = kT, p.viscosity = eta, p.shearRate = shearRate;
  p.brownian = model == "nf" ? StokesianDynamics::BrownianModel::meanField : StokesianDynamics::BrownianModel::full;
  p.solver.tolerance = tolerance;
  p.excludedVolume = delta;
  // A box of a few hundred spheres cannot hold the lubrication cutoff s = 4 of the largest pairs
  // within half its face spacing: the cutoff is lowered to what fits (printed at the end).
  const double aMax = lambda * 1.0, skin = 0.1 * aMax;
  p.nearField.list.skin = real(skin);
  p.nearField.tables.cutoff = std::min(4.0, 0.999 * NearFieldResistance::largestFittingCutoff(box, aMax, skin));
  StokesianDynamics sd(particles, std::make_shared<SpectralEwaldFTS>(far), p);

  const char* checkpointFile = "seasd_shear.checkpoint";
  const char* startFile = "seasd_shear_start.checkpoint";  // the origin of the displacements
  const char* samplesFile = "seasd_shear_samples.dat";
  SuspensionStress stress(10, averageAfter * timeUnit);
  if (resume) loadCheckpoint(startFile, particles, sd);
  else saveCheckpoint(startFile, particles, sd);
  const MeanSquareDisplacement displacements(particles, sd.state().box);
  if (resume) {
    loadCheckpoint(checkpointFile, particles, sd);
    stress.load(samplesFile);
  }
  const long firstStep = long(sd.state().step);
  // Lines for the .dat files, appended at each checkpoint so that the files match the checkpoint.
  std::string stressLines, msdLines;
  char line[1024];
  if (!resume) {
    stressLines = "# time";
    for (const char* name : SuspensionStress::names()) stressLines += std::string(" ") + name;
    for (const char* name : SuspensionStress::names()) stressLines += std::string(" mean_") + name + " error_" + name;
    std::snprintf(line, sizeof line, "\n# eta/eta0, Pi_B/(n kT), Pi_E, Pi_P, N1 and N2/(eta0 gammadot) (/(n kT) at Pe = 0); "
                  "phi = %g, lambda = %g, y2 = %g, Pe = %g, model %s, dt = %g, means from time %g\n",
                  phi, lambda, y2, peclet, model.c_str(), double(dt), averageAfter * timeUnit);
    stressLines += line;
    msdLines = "# time msd_y msd_z (all) then per species type 0, 1: msd_y msd_z\n";
  }
  bool appendOutputs = resume;
  const auto checkpoint = [&] {
    saveCheckpoint(checkpointFile, particles, sd);
    stress.save(samplesFile);
    for (auto [file, text] : {std::pair{"seasd_shear_stress.dat", &stressLines}, {"seasd_shear_msd.dat", &msdLines}}) {
      std::FILE* f = std::fopen(file, appendOutputs ? "a" : "w");
      require(f != nullptr && std::fputs(text->c_str(), f) >= 0 && std::fclose(f) == 0, "seasd_shear: cannot write ", file);
      text->clear();
    }
    appendOutputs = true;
  };
  Trajectory trajectory("seasd_shear.xyz", int(every * 10), resume ? Trajectory::Mode::append : Trajectory::Mode::overwrite);
  Timer timer(system.stream());
  long outerIterations = 0, innerIterations = 0;
  Progress progress(steps, firstStep);
  long step = firstStep;
  for (; step < steps && !(maxSeconds > 0 && timer.seconds() > maxSeconds); ++step) {
    sd.forwardTime();
    outerIterations += sd.lastStep().deterministic.outerIterations + sd.lastStep().brownianStart.outerIterations +
                       sd.lastStep().brownianMidpoint.outerIterations;
    innerIterations += sd.lastStep().deterministic.innerIterations + sd.lastStep().brownianStart.innerIterations +
                       sd.lastStep().brownianMidpoint.innerIterations;
    trajectory.write(particles, sd.state().box, sd.state().step, sd.state().time);
    if (sd.state().step % every == 0) {
      stress.sample(sd, particles);
      const auto& now = stress.last()[0];
      const auto mean = stress.mean()[0], error = stress.error()[0];
      std::snprintf(line, sizeof line, "%.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g", sd.state().time, now.etaE, now.etaB,
                    now.etaP, now.piE, now.piB, now.piP, now.n1, now.n2);
      stressLines += line;
      const double m[] = {mean.etaE, mean.etaB, mean.etaP, mean.piE, mean.piB, mean.piP, mean.n1, mean.n2};
      const double e[] = {error.etaE, error.etaB, error.etaP, error.piE, error.piB, error.piP, error.n1, error.n2};
      for (int k = 0; k < SuspensionStress::observableCount; ++k) {
        std::snprintf(line, sizeof line, " %.6g %.6g", m[k], e[k]);
        stressLines += line;
      }
      stressLines += "\n";
      std::snprintf(line, sizeof line, "%.6g", sd.state().time);
      msdLines += line;
      for (const auto& msd : displacements.measure(particles, sd.state().box)) {
        std::snprintf(line, sizeof line, " %.6g %.6g", msd.y, msd.z);
        msdLines += line;
      }
      msdLines += "\n";
    }
    if (sd.state().step % checkpointEvery == 0) checkpoint();
    progress(step);
  }
  checkpoint();
  const double seconds = timer.seconds();
  const long ran = step - firstStep;
  std::printf("{\"what\": \"seasd_shear\", \"N\": %d, \"phi\": %g, \"lambda\": %g, \"y2\": %g, \"Pe\": %g, \"model\": "
              "\"%s\", \"steps\": %ld, \"steps_done\": %ld, \"steps_this_run\": %ld, \"dt\": %g, \"time\": %g, "
              "\"time_per_step_s\": %.6g, \"outer_iterations_per_step\": %.3g, \"inner_iterations_per_step\": %.3g, "
              "\"lubrication_cutoff_s\": %.4g, \"average_after\": %g, \"samples\": %d",
              n, phi, lambda, y2, peclet, model.c_str(), steps, step, ran, double(dt), sd.state().time / timeUnit,
              ran ? seconds / ran : 0.0, ran ? double(outerIterations) / ran : 0.0, ran ? double(innerIterations) / ran : 0.0,
              p.nearField.tables.cutoff, averageAfter, stress.samples());
  if (stress.samples() > 0) {
    const auto mean = stress.mean()[0], error = stress.error()[0];
    const double m[] = {mean.etaE, mean.etaB, mean.etaP, mean.piE, mean.piB, mean.piP, mean.n1, mean.n2};
    const double e[] = {error.etaE, error.etaB, error.etaP, error.piE, error.piB, error.piP, error.n1, error.n2};
    for (int k = 0; k < SuspensionStress::observableCount; ++k)
      std::printf(", \"%s\": %.5g, \"%s_error\": %.3g", SuspensionStress::names()[k], m[k], SuspensionStress::names()[k],
                  std::isfinite(e[k]) ? e[k] : -1.0);
  }
  std::printf(", \"device\": \"%s\"}\n", system.deviceName().c_str());
}
