#pragma once
// SEASD-nf, the mean-field Brownian approximation (Wang & Brady, J. Comput. Phys. 2016, Sec. 4.4,
// after Banchio & Brady 2003 [39]): in every Brownian quantity (the far-field Brownian force, the
// drift, the Brownian stresslet) the far-field grand mobility 𝔐 is replaced by a diagonal one,
//  * U–F and Ω–T blocks: the far-field short-time translational and rotational self-
//    diffusivities of the sphere's species (Monte Carlo over equilibrium configurations at the
//    same φ without lubrication), d/d₀ = 1 + c₁φ + c₂φ² + c₃φ³, d₀^t = kT/(6πηa_α),
//    d₀^r = kT/(8πηa_α³);
//  * E–S block: the single-particle value 3/(20πηa³) (GrandMobilityFTS.h's selfBlocksFTS);
// flow quantities keep the full hydrodynamic interactions. Table 1 of the paper gives the fits for
// λ = a₂/a₁ = 2, y₂ = 0.5 (fitted for φ up to 0.62). Other systems supply their own fits (the paper:
// monodisperse values as in Banchio & Brady [39], external data) as MeanFieldDiffusivities values.
#include <array>
#include <cmath>
#include <vector>

#include "utils/Error.h"

namespace stokesian::seasd {

// d/d₀ = 1 + c₁φ + c₂φ² + c₃φ³, valid for φ in [0, maxVolumeFraction].
struct DiffusivityFit {
  double c1 = 0, c2 = 0, c3 = 0;
  double maxVolumeFraction = 0;
  double at(double phi) const {
    require(phi >= 0 && phi <= maxVolumeFraction, "SEASD-nf: volume fraction ", phi, " outside the fit's range [0, ",
            maxVolumeFraction, "]");
    return 1 + phi * (c1 + phi * (c2 + phi * c3));
  }
};

// One species' far-field self-diffusivity fits, translational and rotational.
struct MeanFieldDiffusivities {
  DiffusivityFit translation, rotation;
};

// Table 1 (λ = 2, y₂ = 0.5): species 1 (the small spheres, a₁) and 2 (the large, a₂ = 2a₁).
inline std::array<MeanFieldDiffusivities, 2> bidisperseTable1() {
  constexpr double fitted = 0.62;
  return {MeanFieldDiffusivities{{-1.27, 0.536, -0.018, fitted}, {-0.207, -0.131, -0.091, fitted}},
          MeanFieldDiffusivities{{-1.70, 1.005, -0.12, fitted}, {-0.538, -0.312, 0.19, fitted}}};
}

// One species of SEASD-nf: the spheres of one radius and their fits. Species are told apart by
// radius, as in the paper (its species are its sizes, λ = a₂/a₁; Table 1 per size).
struct MeanFieldSpecies {
  double radius = 0;
  MeanFieldDiffusivities diffusivities;
};

// Table 1's species for small radius a₁: {a₁, species 1} and {2a₁, species 2}.
inline std::vector<MeanFieldSpecies> bidisperseTable1Species(double smallRadius) {
  require(smallRadius > 0, "SEASD-nf: small radius ", smallRadius, " must be positive");
  const auto fits = bidisperseTable1();
  return {MeanFieldSpecies{smallRadius, fits[0]}, MeanFieldSpecies{2 * smallRadius, fits[1]}};
}

// The species whose radius equals a to a relative 1e-5 (radii stored in single precision must
// match); InvalidArgument naming a if there is none or more than one.
inline const MeanFieldSpecies& speciesOfRadius(const std::vector<MeanFieldSpecies>& species, double a) {
  constexpr double relativeMatch = 1e-5;
  const MeanFieldSpecies* found = nullptr;
  int matches = 0;
  for (const MeanFieldSpecies& s : species)
    if (std::abs(s.radius - a) <= relativeMatch * std::abs(s.radius)) found = &s, ++matches;
  require(matches == 1, "SEASD-nf: radius ", a, " matches ", matches, " of the ", species.size(),
          " species radii (exactly one needed)");
  return *found;
}

// The diagonal mean-field self mobility of a sphere of radius a (viscosity η) of a species with
// fits `d` at volume fraction φ: translation d^t/kT, rotation d^r/kT, and the isolated stresslet
// block 3/(20πηa³).
struct MeanFieldSelfMobility {
  double translation, rotation, strain;
};
inline MeanFieldSelfMobility meanFieldSelfMobility(const MeanFieldDiffusivities& d, double a, double eta, double phi) {
  require(a > 0 && eta > 0, "SEASD-nf: radius ", a, " and viscosity ", eta, " must be positive");
  constexpr double pi = 3.14159265358979323846;
  return {d.translation.at(phi) / (6 * pi * eta * a), d.rotation.at(phi) / (8 * pi * eta * a * a * a),
          3 / (20 * pi * eta * a * a * a)};
}

}  // namespace stokesian::seasd
