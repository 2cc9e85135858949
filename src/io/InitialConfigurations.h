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

// Lattice spacing cubicLattice() would use, so callers can check it exceeds a contact distance.
real cubicLatticeSpacing(const Box& box, int n);

}  // namespace stokesian
