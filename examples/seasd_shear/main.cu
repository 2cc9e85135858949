// SEASD under steady shear: a bidisperse Brownian suspension in a Lees–Edwards box (Wang & Brady,
// J. Comput. Phys. 2016, Sec. 6.3; defaults: φ = 0.45, λ = 2, y₂ = 0.5, N = 200, δ = 5e-4).
//   seasd_shear [--particles 200] [--phi 0.45] [--size-ratio 2] [--large-fraction 0.5]
//               [--peclet 1] [--steps 1000] [--dt 1e-3] [--delta 5e-4] [--model full|nf]
//               [--tolerance 1e-3] [--output-every 10] [--average-after 0] [--seed K]
//               [--checkpoint-every 1000] [--max-seconds 0] [--resume no|yes]
// Units: small radius a₁ = 1, kT = 1, η = 1/(6π), so that d₀ = kT/(6πηa₁) = 1, the diffusive time
// a₁²/d₀ = 1 and Pe = 6πηa₁³γ̇/kT = γ̇ (Eq. (77)). Time is in diffusive units for Pe ≤ 1 and in
// 1/γ̇ (strain) above, the paper's scaling: --dt, --average-after and the times written are in
// those units.
// Excluded volume (Eq. (89)): the spheres' hard cores have radius b = a/(1 − δ), kept apart by the
// Heyes–Melrose overlap correction (StokesianDynamics::Parameters::excludedVolume); no potential.
// Writes seasd_shear_stress.dat (per sample: time, the instantaneous observables of
// SuspensionStress.h and their running means with block-average error bars), seasd_shear_msd.dat
// (the mean-square displacements along y (gradient) and z (vorticity), all and per species, whose
// slopes give the long-time self-diffusivities of Eq. (95), io/MeanSquareDisplacement.h) and seasd_shear.xyz; prints
// one JSON line with the means and error bars at the end. The means leave out samples before
// --average-after, the start-up transient (NaN in the running means until then).
// Long runs (the paper averages over 150 time units) go in pieces: at the start, every
// --checkpoint-every steps, after --max-seconds of stepping (0: no limit) and at the end, the run
// appends its new output lines and saves seasd_shear.checkpoint (io/Checkpoint.h, with the stress
// samples and the output files' sizes). `--resume yes` (same physics options and seed, checked)
// continues from there to --steps steps in all; a job killed between checkpoints loses only the
// steps since the last one (the outputs are cut back to the checkpoint).
#include <stokesian.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>


using namespace stokesian;

namespace {

// The run's text outputs, kept consistent with its checkpoint: lines are buffered and appended at
// each checkpoint, whose userData records the files' sizes; a resumed run first cuts the files
// back to those sizes (dropping what a killed job wrote after its last checkpoint, trajectory
// frames included), then appends.
class OutputFiles {
 public:
  // A fresh run empties the files; a resumed one keeps them for restore().
  OutputFiles(std::vector<std::string> names, bool fresh) : names_(std::move(names)), pending_(names_.size()) {
    if (fresh)
      for (const std::string& name : names_) std::ofstream(name, std::ios::trunc);
  }
  const std::string& name(int k) const { return names_[k]; }
  void append(int k, const std::string& text) { pending_[k] += text; }
  void flush() {
    for (std::size_t k = 0; k < names_.size(); ++k) {
      std::ofstream out(names_[k], std::ios::app);
      out << pending_[k];
      require(out.good(), "seasd_shear: cannot write ", names_[k]);
      pending_[k].clear();
    }
  }
  void save(std::ostream& state) const {
    for (const std::string& name : names_) state << name << ' ' << std::filesystem::file_size(name) << '\n';
  }
  void restore(std::istream& state) {
    for (const std::string& name : names_) {
      std::string savedName;
      std::uintmax_t size = 0;
      state >> savedName >> size;
      require(state.good() && savedName == name, "seasd_shear --resume: the checkpoint does not list ", name);
      require(std::filesystem::exists(name) && std::filesystem::file_size(name) >= size, "seasd_shear --resume: ",
              name, " is missing or shorter than at the checkpoint (", size, " bytes)");
      std::filesystem::resize_file(name, size);
    }
  }

 private:
  std::vector<std::string> names_;
  std::vector<std::string> pending_;
};

}  // namespace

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

  // The physics options: a resumed run must have the same (checked against the checkpoint).
  char line[1024];
  std::snprintf(line, sizeof line, "N %d phi %.17g lambda %.17g y2 %.17g Pe %.17g dt %.17g delta %.17g model %s "
                "tolerance %.17g output-every %ld average-after %.17g", n, phi, lambda, y2, peclet, scaledStep, delta,
                model.c_str(), tolerance, every, averageAfter);
  const std::string physics = line;
  const char* checkpointFile = "seasd_shear.checkpoint";
  const char* startFile = "seasd_shear_start.checkpoint";  // the origin of the displacements
  SuspensionStress stress(10, averageAfter * timeUnit);
  OutputFiles outputs({"seasd_shear_stress.dat", "seasd_shear_msd.dat", "seasd_shear.xyz"}, /*fresh=*/!resume);
  if (resume) loadCheckpoint(startFile, particles, sd);
  else saveCheckpoint(startFile, particles, sd);
  const MeanSquareDisplacement displacements(particles, sd.state().box);
  if (resume) {
    std::istringstream saved(loadCheckpoint(checkpointFile, particles, sd));
    std::string savedPhysics;
    std::getline(saved, savedPhysics);
    require(savedPhysics == physics, "seasd_shear --resume: ", checkpointFile, " was written with\n  ", savedPhysics,
            "\nbut this run has\n  ", physics);
    outputs.restore(saved);  // truncates the files to their sizes at the checkpoint
    stress.load(saved);
  } else {
    std::string header = "# time";
    for (const char* name : SuspensionStress::names()) header += std::string(" ") + name;
    for (const char* name : SuspensionStress::names()) header += std::string(" mean_") + name + " error_" + name;
    std::snprintf(line, sizeof line, "\n# eta/eta0, Pi_B/(n kT), Pi_E, Pi_P, N1 and N2/(eta0 gammadot) (/(n kT) at Pe = 0); "
                  "time in %s; %s\n", timeUnit == 1 ? "a^2/d0" : "1/gammadot (strain)", physics.c_str());
    outputs.append(0, header + line);
    outputs.append(1, "# time msd_y msd_z (all) then per species type 0, 1: msd_y msd_z (a^2)\n");
  }
  const auto checkpoint = [&] {
    outputs.flush();
    std::ostringstream state;
    state << physics << '\n';
    outputs.save(state);
    stress.save(state);
    saveCheckpoint(checkpointFile, particles, sd, state.str());
  };
  if (!resume) checkpoint();  // so that a resume never meets another run's files
  Trajectory trajectory(outputs.name(2), int(every * 10), Trajectory::Mode::append);
  Timer timer(system.stream());
  long outerIterations = 0, innerIterations = 0;
  const long firstStep = long(sd.state().step);
  Progress progress(steps, 2.0, firstStep);
  long step = firstStep;
  for (; step < steps && !(maxSeconds > 0 && timer.seconds() > maxSeconds); ++step) {
    sd.forwardTime();
    outerIterations += sd.lastStep().deterministic.outerIterations + sd.lastStep().brownianStart.outerIterations +
                       sd.lastStep().brownianMidpoint.outerIterations;
    innerIterations += sd.lastStep().deterministic.innerIterations + sd.lastStep().brownianStart.innerIterations +
                       sd.lastStep().brownianMidpoint.innerIterations;
    trajectory.write(particles, sd.state().box, sd.state().step, sd.state().time);
    if (sd.state().step % every == 0) {
      const double time = sd.state().time / timeUnit;
      stress.sample(sd, particles);
      const auto& now = stress.last()[0];
      const auto mean = stress.mean()[0], error = stress.error()[0];
      std::string row;
      std::snprintf(line, sizeof line, "%.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g", time, now.etaE, now.etaB,
                    now.etaP, now.piE, now.piB, now.piP, now.n1, now.n2);
      row += line;
      const double m[] = {mean.etaE, mean.etaB, mean.etaP, mean.piE, mean.piB, mean.piP, mean.n1, mean.n2};
      const double e[] = {error.etaE, error.etaB, error.etaP, error.piE, error.piB, error.piP, error.n1, error.n2};
      for (int k = 0; k < SuspensionStress::observableCount; ++k) {
        std::snprintf(line, sizeof line, " %.6g %.6g", m[k], e[k]);
        row += line;
      }
      outputs.append(0, row + "\n");
      std::snprintf(line, sizeof line, "%.6g", time);
      row = line;
      for (const auto& msd : displacements.measure(particles, sd.state().box)) {
        std::snprintf(line, sizeof line, " %.6g %.6g", msd.y, msd.z);
        row += line;
      }
      outputs.append(1, row + "\n");
    }
    if (sd.state().step % checkpointEvery == 0) checkpoint();
    progress(step);
  }
  if (sd.state().step % checkpointEvery != 0) checkpoint();
  const double seconds = timer.seconds();
  const long ran = step - firstStep;
  std::printf("{\"what\": \"seasd_shear\", \"N\": %d, \"phi\": %g, \"lambda\": %g, \"y2\": %g, \"Pe\": %g, \"model\": "
              "\"%s\", \"steps\": %ld, \"steps_done\": %ld, \"steps_this_run\": %ld, \"dt\": %g, \"time\": %g, "
              "\"time_unit\": \"%s\", "
              "\"time_per_step_s\": %.6g, \"outer_iterations_per_step\": %.3g, \"inner_iterations_per_step\": %.3g, "
              "\"lubrication_cutoff_s\": %.4g, \"average_after\": %g, \"samples\": %d",
              n, phi, lambda, y2, peclet, model.c_str(), steps, step, ran, scaledStep, sd.state().time / timeUnit,
              timeUnit == 1 ? "diffusive" : "strain", ran ? seconds / ran : 0.0, ran ? double(outerIterations) / ran : 0.0,
              ran ? double(innerIterations) / ran : 0.0, p.nearField.tables.cutoff, averageAfter, stress.samples());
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
