#pragma once
// SuspensionStress: the bulk rheology of a StokesianDynamics run (SEASD, Wang & Brady 2016,
// Eqs. (64) and (84)–(94)), sampled after steps and averaged with error bars.
//
// Particle stress per species α (the paper's hydrodynamic sign: a sphere held in a straining flow
// has S^E = +(20/3)πηa³E∞; this library's stresslets are exerted on the fluid, S = −S^H):
//     n⟨S^X⟩_α = (1/V) Σ_{i∈α} S^{X,H}_i,   S^{X,H}_i = −(S̄_i + ⅓ P_i I),   X = E, B, P,
// S̄_i the stresslet 5-vector as a matrix (utils/SymmetricTraceless.h) and P_i its pressure moment
// (the trace, StokesianDynamics::Stresslets::*Pressure; zero when the far field has none). The
// interparticle part adds the virial −r F^P of Eq. (66): (1/V) Σ_{i∈α} W_i (ParticleData::Virial).
// With γ̇ the shear rate (xy: x velocity, y gradient, z vorticity) the sample's observables are
//     η^E = n⟨S^E⟩_xy / γ̇,  η^B = n⟨S^B⟩_xy / γ̇,  η^P = n⟨S^P⟩_xy / γ̇                    (90)
//     Π^E = −⅓ n⟨S^E⟩:I,  Π^B = n kT − ⅓ n⟨S^B⟩:I,  Π^P = −⅓ n⟨S^P⟩:I                   (91)
//     N₁ = Σ_xx − Σ_yy,  N₂ = Σ_yy − Σ_zz  of the particle stress n(⟨S^E⟩ + ⟨S^P⟩ + ⟨S^B⟩)    (92)
// (the solvent 2η₀E∞ and −p I add nothing to N₁, N₂), each also per species (the species' share
// of the sum, so the fractions of Eqs. (93)–(94) are ratios of these). Viscosities are reported
// as η/η₀; Π^B divided by n kT; Π^E, Π^P, N₁, N₂ by η₀γ̇ under shear (the paper's scalings, Figs.
// 15-16), by n kT without. Under no shear the viscosities are not defined and are reported as 0.
//
// Averages: every sample is kept with its time; means and error bars use the samples at times
// >= averageAfter (to 1e-6 relative, so that accumulated rounding of the time does not drop the
// sample at averageAfter; the start-up transient is left out), NaN while there are none. The
// error bar of a mean is the standard error over `blocks` contiguous blocks of equal length
// (block averaging, so that correlated samples do not understate it), NaN when there are fewer
// averaged samples than blocks.
//
// Restarts: save() writes every sample as text (a header line "stokesian-suspension-stress 1
// <groups> <samples>", then per sample its time and the observables of each group in the order
// of names(), NaN as "nan"); load() replaces this object's samples by the saved ones, so that a
// run resumed from a checkpoint (io/Checkpoint.h, as its userData) averages over the whole run.
#include <array>
#include <iosfwd>
#include <string>
#include <vector>

namespace stokesian {

class ParticleData;
class StokesianDynamics;

class SuspensionStress {
 public:
  // The observables of one sample, for all particles ([0]) and per species (type t at [t + 1]).
  struct Observables {
    double etaE = 0, etaB = 0, etaP = 0;  // η^X / η₀
    double piE = 0, piB = 0, piP = 0;     // Π^B / (n kT), including the ideal 1; Π^E, Π^P / (η₀ γ̇) (/ (n kT) without shear)
    double n1 = 0, n2 = 0;                // N₁, N₂ / (η₀ γ̇) (/ (n kT) without shear)
  };
  static constexpr int observableCount = 8;
  static const std::array<const char*, observableCount>& names();

  explicit SuspensionStress(int blocks = 10, double averageAfter = 0);

  // Reads the stresslets of the integrator's last step, the particles' virials (the integrator
  // computes them with the forces) and types, and the box volume, shear rate, kT and η of the
  // step's state. Copies N-sized arrays to the host: call it at a sampling interval.
  void sample(StokesianDynamics& integrator, ParticleData& particles);

  int recorded() const { return int(samples_.size()); }
  int samples() const { return int(samples_.size()) - firstAveraged(); }  // those averaged
  int species() const { return species_; }
  // The last sample, and the means with their error bars, per group (0: all, t + 1: type t).
  const std::vector<Observables>& last() const { return samples_.back(); }
  std::vector<Observables> mean() const;
  std::vector<Observables> error() const;

  void save(std::ostream& out) const;
  void load(std::istream& in);  // InvalidArgument naming what does not parse

 private:
  int firstAveraged() const;  // index of the first sample at time >= averageAfter

  int blocks_;
  double averageAfter_;
  int species_ = 0;
  std::vector<double> times_;
  std::vector<std::vector<Observables>> samples_;
};

}  // namespace stokesian
