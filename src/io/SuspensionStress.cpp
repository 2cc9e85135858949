#include "io/SuspensionStress.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <istream>
#include <limits>
#include <ostream>

#include "Integrator/StokesianDynamics.h"
#include "core/ParticleData.h"
#include "utils/Error.h"
#include "utils/SymmetricTraceless.h"

namespace stokesian {

namespace {

using Tensor = std::array<std::array<double, 3>, 3>;

// S^H = −(S̄ + ⅓ P I) of one particle, added to `sum`.
void addHydrodynamic(const real* s5, double pressure, Tensor& sum) {
  double s[5], m[3][3];
  for (int c = 0; c < 5; ++c) s[c] = s5[c];
  symmetricTracelessToMatrix(s, m);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) sum[a][b] -= m[a][b] + (a == b ? pressure / 3 : 0.0);
}

void addVirial(const Virial& w, Tensor& sum) {
  sum[0][0] += w.xx, sum[1][1] += w.yy, sum[2][2] += w.zz;
  sum[0][1] += w.xy, sum[1][0] += w.xy;
  sum[0][2] += w.xz, sum[2][0] += w.xz;
  sum[1][2] += w.yz, sum[2][1] += w.yz;
}

double trace(const Tensor& t) { return t[0][0] + t[1][1] + t[2][2]; }

}  // namespace

const std::array<const char*, SuspensionStress::observableCount>& SuspensionStress::names() {
  static const std::array<const char*, observableCount> n{"eta_E", "eta_B", "eta_P", "Pi_E",
                                                          "Pi_B",  "Pi_P",  "N1",    "N2"};
  return n;
}

SuspensionStress::SuspensionStress(int blocks, double averageAfter) : blocks_(blocks), averageAfter_(averageAfter) {
  require(blocks >= 2, detail::concat("SuspensionStress: blocks = ", blocks, " (need at least 2 for an error bar)"));
  require(std::isfinite(averageAfter), "SuspensionStress: averageAfter must be finite, got ", averageAfter);
}

void SuspensionStress::sample(StokesianDynamics& integrator, ParticleData& particles) {
  const SimulationState& state = integrator.state();
  const StokesianDynamics::Stresslets& s = integrator.stresslets();
  const int n = particles.size();
  require(int(s.flow.size()) == 5 * n, "SuspensionStress::sample: the integrator has not made a step yet");
  const std::vector<real> flow = s.flow.toHost(), brownian = s.brownian.toHost();
  const std::vector<real> flowP = s.flowPressure.size() ? s.flowPressure.toHost() : std::vector<real>();
  const std::vector<real> brownianP = s.brownianPressure.size() ? s.brownianPressure.toHost() : std::vector<real>();
  const std::vector<Virial> virial = particles.virials().toHost();
  const std::vector<int> type = particles.types().toHost();
  const int groups = particles.numberOfTypes() + 1;
  if (species_ == 0) species_ = groups - 1;
  require(species_ == groups - 1, "SuspensionStress::sample: the particles have ", groups - 1,
          " types, the samples so far (or loaded) ", species_);

  const Real3 L = state.box.lengths();
  require(state.box.isPeriodic(0) && state.box.isPeriodic(1) && state.box.isPeriodic(2),
          "SuspensionStress::sample: the bulk stress needs a periodic box (its volume)");
  const double volume = double(L.x) * L.y * L.z;
  const double kT = state.temperature, eta = state.viscosity, shear = state.shearRate;
  const double nkT = n / volume * kT;

  // Per group: Σ S^{E+P,H} (flow solve), Σ S^{B,H}, Σ W.
  std::vector<Tensor> sumFlow(groups, Tensor{}), sumBrownian(groups, Tensor{}), sumVirial(groups, Tensor{});
  std::vector<int> count(groups, 0);
  for (int i = 0; i < n; ++i) {
    for (int g : {0, type[i] + 1}) {
      addHydrodynamic(&flow[5 * i], flowP.empty() ? 0.0 : double(flowP[i]), sumFlow[g]);
      addHydrodynamic(&brownian[5 * i], brownianP.empty() ? 0.0 : double(brownianP[i]), sumBrownian[g]);
      if (!virial.empty()) addVirial(virial[i], sumVirial[g]);
      ++count[g];
    }
  }
  std::vector<Observables> out(groups);
  for (int g = 0; g < groups; ++g) {
    Observables& o = out[g];
    // The flow solve holds S^E + S^{P,H}; with the virial it is S^E + S^P. S^E and S^{P,H} are
    // reported together as "E" (the paper finds the interparticle stresslet negligible for hard
    // spheres, Sec. 6.3), the virial as "P".
    const Tensor& e = sumFlow[g];
    const Tensor& b = sumBrownian[g];
    const Tensor& p = sumVirial[g];
    const double shareOfIdeal = double(count[g]) / n;  // the group's share of n kT
    if (shear != 0) {
      o.etaE = e[0][1] / volume / (eta * shear);
      o.etaB = b[0][1] / volume / (eta * shear);
      o.etaP = p[0][1] / volume / (eta * shear);
    }
    const double pressureUnit = kT > 0 ? nkT : std::numeric_limits<double>::quiet_NaN();
    // The flow-driven parts scale with η₀γ̇ under shear (SEASD Figs. 15-16), the Brownian one with nkT.
    const double flowUnit = shear != 0 ? eta * shear : pressureUnit;
    o.piE = -trace(e) / 3 / volume / flowUnit;
    o.piB = (shareOfIdeal * nkT - trace(b) / 3 / volume) / pressureUnit;
    o.piP = -trace(p) / 3 / volume / flowUnit;
    Tensor total{};
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) total[a][c] = (e[a][c] + b[a][c] + p[a][c]) / volume;
    const double normalUnit = flowUnit;
    o.n1 = (total[0][0] - total[1][1]) / normalUnit;
    o.n2 = (total[1][1] - total[2][2]) / normalUnit;
  }
  samples_.push_back(std::move(out));
  times_.push_back(state.time);
}

namespace {
// The observables in the order of names().
constexpr double SuspensionStress::Observables::*fields[SuspensionStress::observableCount] = {
    &SuspensionStress::Observables::etaE, &SuspensionStress::Observables::etaB, &SuspensionStress::Observables::etaP,
    &SuspensionStress::Observables::piE,  &SuspensionStress::Observables::piB,  &SuspensionStress::Observables::piP,
    &SuspensionStress::Observables::n1,   &SuspensionStress::Observables::n2};
}  // namespace

int SuspensionStress::firstAveraged() const {
  const double start = averageAfter_ - 1e-6 * std::abs(averageAfter_);
  int first = 0;
  while (first < int(times_.size()) && times_[first] < start) ++first;
  return first;
}

std::vector<SuspensionStress::Observables> SuspensionStress::mean() const {
  const int groups = species_ + 1, first = firstAveraged(), count = samples();
  std::vector<Observables> m(groups);
  if (count == 0) {
    for (Observables& o : m)
      for (int k = 0; k < observableCount; ++k) o.*fields[k] = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  for (int i = first; i < recorded(); ++i)
    for (int g = 0; g < groups; ++g)
      for (int k = 0; k < observableCount; ++k) m[g].*fields[k] += samples_[i][g].*fields[k] / count;
  return m;
}

std::vector<SuspensionStress::Observables> SuspensionStress::error() const {
  const int groups = species_ + 1, first = firstAveraged();
  std::vector<Observables> e(groups);
  const int perBlock = samples() / blocks_;
  for (int g = 0; g < groups; ++g)
    for (int k = 0; k < observableCount; ++k) {
      if (perBlock == 0) {
        e[g].*fields[k] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      std::vector<double> blockMean(blocks_, 0.0);
      for (int b = 0; b < blocks_; ++b)
        for (int j = 0; j < perBlock; ++j)
          blockMean[b] += samples_[first + b * perBlock + j][g].*fields[k] / perBlock;
      double mu = 0, var = 0;
      for (double v : blockMean) mu += v / blocks_;
      for (double v : blockMean) var += (v - mu) * (v - mu) / (blocks_ - 1);
      e[g].*fields[k] = std::sqrt(var / blocks_);
    }
  return e;
}

void SuspensionStress::save(std::ostream& out) const {
  char number[32];
  out << "stokesian-suspension-stress 1 " << species_ + 1 << ' ' << recorded() << '\n';
  for (int i = 0; i < recorded(); ++i) {
    std::snprintf(number, sizeof number, "%.17g", times_[i]);
    out << number;
    for (const Observables& o : samples_[i])
      for (int k = 0; k < observableCount; ++k) {
        std::snprintf(number, sizeof number, " %.17g", o.*fields[k]);
        out << number;
      }
    out << '\n';
  }
}

void SuspensionStress::load(std::istream& in) {
  std::string magic;
  int version = 0, groups = 0, count = -1;
  in >> magic >> version >> groups >> count;
  require(!in.fail() && magic == "stokesian-suspension-stress" && version == 1 && groups >= 2 && count >= 0,
          "SuspensionStress::load: expected 'stokesian-suspension-stress 1 <groups >= 2> <samples >= 0>', read '",
          magic, " ", version, " ", groups, " ", count, "'");
  // Numbers as tokens through strtod, which reads the "nan" and "inf" that %g writes.
  const auto number = [&](int sample) {
    std::string token;
    in >> token;
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    require(!in.fail() && !token.empty() && *end == '\0', "SuspensionStress::load: sample ", sample, " of ", count,
            ": '", token, "' is not a number");
    return value;
  };
  std::vector<double> times(count);
  std::vector<std::vector<Observables>> samples(count, std::vector<Observables>(groups));
  for (int i = 0; i < count; ++i) {
    times[i] = number(i);
    for (Observables& o : samples[i])
      for (int k = 0; k < observableCount; ++k) o.*fields[k] = number(i);
  }
  species_ = groups - 1;
  times_ = std::move(times);
  samples_ = std::move(samples);
}

}  // namespace stokesian
