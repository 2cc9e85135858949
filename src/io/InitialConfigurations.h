#pragma once
// Starting configurations for examples and tests.
#include <cstdint>
#include <vector>

#include "utils/Vector.h"

namespace stokesian {

class Box;

// n points on the coarsest simple-cubic lattice that holds them, filling the box's periodic
// extent (open axes: the same spacing as x), centred on the origin, each displaced by a uniform
// random offset of at most `jitter` per axis (seeded). Throws InvalidArgument if the box is not
// periodic in x.
std::vector<Real3> cubicLattice(const Box& box, int n, real jitter = 0, std::uint64_t seed = 1);

// n points on the coarsest square lattice that holds them in the xy extent of a box periodic in x
// and y (⌈√(n Lx/Ly)⌉ columns, spacing Lx/columns along x and Ly/rows along y), centred on the
// origin, each moved in x and y by a uniform random offset of at most `jitter`, at heights uniform
// in [zLow, zHigh] (seeded): a monolayer above a wall, e.g. sedimented microrollers. Throws
// InvalidArgument if the box is not periodic in x and y or zLow > zHigh.
std::vector<Real3> squareLayer(const Box& box, int n, real zLow, real zHigh, real jitter = 0, std::uint64_t seed = 1);

// A bidisperse suspension in a cubic periodic box (SEASD Sec. 2.1, Eq. (1) with erratum E1):
// small spheres of radius a₁ = smallRadius (type 0) and large ones of radius λ a₁ (type 1),
// the large ones holding the fraction y₂ of the solid volume fraction φ. The number of large
// spheres is the nearest integer to N x₂, x₂ = (y₂/λ³) / ((1 - y₂) + y₂/λ³) the number fraction
// (λ = 2, y₂ = 0.5: x₂ = 1/9); the box edge gives exactly φ for the integer split. λ = 1 or
// y₂ = 0 is monodisperse. The large spheres come first in id order.
struct BidisperseSuspension {
  std::vector<real> radii;
  std::vector<int> types;
  int large = 0;         // number of large spheres
  real boxLength = 0;
};
BidisperseSuspension bidisperseSuspension(int n, double phi, double sizeRatio, double largeVolumeFraction,
                                          real smallRadius = 1);
// The number fraction x₂ = (y₂/λ³) / ((1 - y₂) + y₂/λ³) of the large spheres (the split above).
double largeNumberFraction(double sizeRatio, double largeVolumeFraction);

// Random non-overlapping spheres of the given radii (any polydispersity) filling a box periodic
// along x, y and z (strain 0): an equilibrium-like hard-sphere configuration for SEASD runs and
// static averages (SEASD Sec. 6: packed, then equilibrated). Placed at random with all radii
// scaled down, then grown in 40 steps back to full size, each step followed by overlap relaxation
// (every overlapping pair pushed apart along its line of centres until none is left) and 5 sweeps
// of hard-sphere Monte Carlo displacements (acceptance kept near 40%); then `monteCarloSweeps`
// sweeps at full size undo the contact network the relaxation leaves. The default 1000 brings the
// near-contact pair density to the equilibrium (Carnahan–Starling contact value) at φ = 0.45
// (test_initial_configurations); 100 leaves several times too many near-touching pairs at φ = 0.5,
// which inflates every lubrication-dominated average (diffusivities, viscosity, Π). Spheres of radius a_i are kept at centre distances
// >= contactFactor (a_i + a_j) (contactFactor >= 1, e.g. 1/(1 - δ) for the excluded-volume radii
// of SEASD Eq. (89)). Host code with a cell list: O(N) per sweep. Throws InvalidArgument when the
// volume fraction (of the contactFactor-scaled spheres) exceeds 0.62, near random close packing,
// where this growth no longer converges, or when the relaxation stalls (naming the largest overlap).
std::vector<Real3> randomHardSpheres(const Box& box, const std::vector<real>& radii, std::uint64_t seed,
                                     int monteCarloSweeps = 1000, double contactFactor = 1);

// A bidisperse suspension (bidisperseSuspension's radii and types) of about n spheres at random
// hard-sphere positions, for benchmarks at large N: k³ periodic copies, k = ⌈∛(n / cellSize)⌉, of
// one randomHardSpheres cell of round(n / k³) spheres (seed, monteCarloSweeps and contactFactor as
// there), so it costs one cell's generation (randomHardSpheres itself takes ~50 s for 10⁴ spheres
// at φ = 0.45 on one core, in its overlap relaxation). The structure repeats with the cell's
// period; the distances between copies are the cell's periodic-image distances, so no two spheres
// overlap. k³ · round(n / k³) spheres in copy-major order (copy c holds c·m … c·m + m - 1, the
// large spheres first within each copy); suspension.large counts all copies' large spheres and
// suspension.boxLength is k times the cell's. k = 1 is randomHardSpheres in the whole box.
struct TiledSuspension {
  BidisperseSuspension suspension;
  std::vector<Real3> positions;
  int copiesPerAxis = 1;
};
TiledSuspension tiledBidisperseHardSpheres(int n, double phi, double sizeRatio, double largeVolumeFraction,
                                           std::uint64_t seed, int monteCarloSweeps = 0, double contactFactor = 1,
                                           int cellSize = 3000);

// Lattice spacing cubicLattice() would use, so callers can check it exceeds a contact distance.
real cubicLatticeSpacing(const Box& box, int n);

}  // namespace stokesian
