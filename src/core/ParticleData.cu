#include "core/ParticleData.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

ParticleData::ParticleData(System& system, int numberOfParticles)
    : system_(system), n_(numberOfParticles) {
  require(numberOfParticles > 0, "ParticleData: number of particles must be positive, got ", numberOfParticles);
  for (auto* b : {&position_, &force_, &torque_, &velocity_, &angularVelocity_}) {
    b->resize(n_);
    b->fillZero(system_.stream());
  }
  image_.resize(n_);
  image_.fillZero(system_.stream());
  orientation_.copyFromHost(std::vector<Quaternion>(n_, Quaternion::identity()));
  radius_.copyFromHost(std::vector<real>(n_, real(1)));
  type_.resize(n_);
  type_.fillZero(system_.stream());
  id_.resize(n_);
  indexOfId_.resize(n_);
  algorithms::iota(id_.data(), n_, system_.stream());
  algorithms::iota(indexOfId_.data(), n_, system_.stream());
}

void ParticleData::requireSize(std::size_t size, const char* what) const {
  require(size == std::size_t(n_), "ParticleData::", what, ": got ", size, " values for ", n_, " particles");
}

namespace {
// Host arrays are in id order; device arrays in storage order: out[storage[id]] = in[id].
template <class T>
void scatterFromHost(DeviceBuffer<T>& target, const std::vector<T>& hostInIdOrder,
                     const DeviceBuffer<int>& storageIndexOfId, const Stream& stream) {
  DeviceBuffer<T> staged(hostInIdOrder);
  const T* in = staged.data();
  T* out = target.data();
  const int* where = storageIndexOfId.data();
  parallelFor(int(hostInIdOrder.size()), SK_LAMBDA(int id) { out[where[id]] = in[id]; }, stream);
  stream.synchronize();  // `staged` dies at return
}

template <class T>
std::vector<T> gatherToHost(const DeviceBuffer<T>& source, const DeviceBuffer<int>& storageIndexOfId,
                            const Stream& stream) {
  DeviceBuffer<T> staged(source.size());
  algorithms::gather(storageIndexOfId.data(), int(source.size()), source.data(), staged.data(), stream);
  return staged.toHost();
}

// buffer[i] <- buffer[newToOld[i]]
template <class T>
void permute(DeviceBuffer<T>& buffer, const DeviceBuffer<int>& newToOld, const Stream& stream) {
  if (buffer.empty()) return;
  DeviceBuffer<T> permuted(buffer.size());
  algorithms::gather(newToOld.data(), int(buffer.size()), buffer.data(), permuted.data(), stream);
  buffer = std::move(permuted);
}

// Smallest or largest coordinate `axis` of all positions.
real positionExtreme(const DeviceBuffer<Real3>& positions, int axis, bool largest, const Stream& stream) {
  const Real3* r = positions.data();
  return algorithms::transformReduce(
      int(positions.size()), SK_LAMBDA(int i) { return axis == 0 ? r[i].x : axis == 1 ? r[i].y : r[i].z; },
      largest ? real(-1e30) : real(1e30),
      SK_LAMBDA(real a, real b) { return largest ? (a > b ? a : b) : (a < b ? a : b); }, stream);
}

// Spreads the low 10 bits of v to every third bit (Morton interleave).
SK_INLINE std::uint32_t spreadBits(std::uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000FF;
  v = (v | (v << 8)) & 0x0300F00F;
  v = (v | (v << 4)) & 0x030C30C3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}
}  // namespace

void ParticleData::setPositions(const std::vector<Real3>& positions) {
  requireSize(positions.size(), "setPositions");
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Real3 r = positions[i];
    require(std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z), "ParticleData::setPositions: particle ",
            i, " has a non-finite position (", r.x, ", ", r.y, ", ", r.z, ")");
  }
  scatterFromHost(position_, positions, indexOfId_, system_.stream());
  image_.fillZero(system_.stream());
}

void ParticleData::setRadii(const std::vector<real>& radii) {
  requireSize(radii.size(), "setRadii");
  for (std::size_t i = 0; i < radii.size(); ++i)
    require(radii[i] > 0 && std::isfinite(radii[i]), "ParticleData::setRadii: particle ", i,
            " has radius ", radii[i], "; radii must be positive and finite");
  scatterFromHost(radius_, radii, indexOfId_, system_.stream());
}

void ParticleData::setTypes(const std::vector<int>& types) {
  requireSize(types.size(), "setTypes");
  int maxType = 0;
  for (std::size_t i = 0; i < types.size(); ++i) {
    require(types[i] >= 0, "ParticleData::setTypes: particle ", i, " has type ", types[i], "; types are >= 0");
    maxType = std::max(maxType, types[i]);
  }
  numberOfTypes_ = maxType + 1;
  scatterFromHost(type_, types, indexOfId_, system_.stream());
}

void ParticleData::setOrientations(const std::vector<Quaternion>& orientations) {
  requireSize(orientations.size(), "setOrientations");
  std::vector<Quaternion> unit(orientations.size());
  for (std::size_t i = 0; i < orientations.size(); ++i) {
    const Quaternion q = orientations[i];
    const double n = std::sqrt(double(q.w) * q.w + double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z);
    require(n > 0 && std::isfinite(n), "ParticleData::setOrientations: particle ", i, " has quaternion (",
            q.w, ", ", q.x, ", ", q.y, ", ", q.z, "); orientations must be nonzero and finite");
    // in double: in `real` the squares of a very small or large (accepted) quaternion under- or overflow.
    // A quaternion already unit to rounding is kept bit for bit (a restored checkpoint continues exactly).
    const bool unitAlready = std::abs(n - 1) <= 4 * std::numeric_limits<real>::epsilon();
    unit[i] = unitAlready ? q : Quaternion{real(q.w / n), real(q.x / n), real(q.y / n), real(q.z / n)};
  }
  scatterFromHost(orientation_, unit, indexOfId_, system_.stream());
}

void ParticleData::setImages(const std::vector<Int3>& images) {
  requireSize(images.size(), "setImages");
  scatterFromHost(image_, images, indexOfId_, system_.stream());
}

void ParticleData::setVelocities(const std::vector<Real3>& velocities) {
  requireSize(velocities.size(), "setVelocities");
  scatterFromHost(velocity_, velocities, indexOfId_, system_.stream());
}

void ParticleData::setAngularVelocities(const std::vector<Real3>& angularVelocities) {
  requireSize(angularVelocities.size(), "setAngularVelocities");
  scatterFromHost(angularVelocity_, angularVelocities, indexOfId_, system_.stream());
}

std::vector<Real3> ParticleData::getPositions() const { return gatherToHost(position_, indexOfId_, system_.stream()); }
std::vector<Real3> ParticleData::getForces() const { return gatherToHost(force_, indexOfId_, system_.stream()); }
std::vector<Real3> ParticleData::getTorques() const { return gatherToHost(torque_, indexOfId_, system_.stream()); }
std::vector<Real3> ParticleData::getVelocities() const { return gatherToHost(velocity_, indexOfId_, system_.stream()); }
std::vector<Real3> ParticleData::getAngularVelocities() const { return gatherToHost(angularVelocity_, indexOfId_, system_.stream()); }
std::vector<Quaternion> ParticleData::getOrientations() const { return gatherToHost(orientation_, indexOfId_, system_.stream()); }
std::vector<Int3> ParticleData::getImages() const { return gatherToHost(image_, indexOfId_, system_.stream()); }
std::vector<real> ParticleData::getRadii() const { return gatherToHost(radius_, indexOfId_, system_.stream()); }
std::vector<int> ParticleData::getTypes() const { return gatherToHost(type_, indexOfId_, system_.stream()); }
std::vector<real> ParticleData::getEnergies() const {
  return energy_.empty() ? std::vector<real>(n_, 0) : gatherToHost(energy_, indexOfId_, system_.stream());
}
std::vector<Virial> ParticleData::getVirials() const {
  return virial_.empty() ? std::vector<Virial>(n_, Virial{}) : gatherToHost(virial_, indexOfId_, system_.stream());
}

std::vector<Real3> ParticleData::getUnwrappedPositions(const Box& box) const {
  std::vector<Real3> r = getPositions();
  const std::vector<Int3> image = getImages();
  const Real3 L = box.lengths();
  for (int i = 0; i < n_; ++i) {
    const Int3 n = image[i];
    r[i].x += n.x * L.x + n.y * box.strain() * L.y;
    r[i].y += n.y * L.y;
    r[i].z += n.z * L.z;
  }
  return r;
}

real ParticleData::minRadius() const {
  const real* a = radius_.data();
  return algorithms::transformReduce(
      n_, SK_LAMBDA(int i) { return a[i]; }, std::numeric_limits<real>::max(), algorithms::Minimum{}, system_.stream());
}

real ParticleData::maxRadius() const {
  const real* a = radius_.data();
  return algorithms::transformReduce(n_, SK_LAMBDA(int i) { return a[i]; }, real(0), algorithms::Maximum{},
                                     system_.stream());
}

DeviceBuffer<real>& ParticleData::energies() {
  if (energy_.empty()) {
    energy_.resize(n_);
    energy_.fillZero(system_.stream());
  }
  return energy_;
}

DeviceBuffer<Virial>& ParticleData::virials() {
  if (virial_.empty()) {
    virial_.resize(n_);
    virial_.fillZero(system_.stream());
  }
  return virial_;
}

void ParticleData::sortByCell(const Box& box, real cellSize) {
  require(cellSize > 0, "ParticleData::sortByCell: cell size must be positive, got ", cellSize);
  const Stream& s = system_.stream();
  const Real3* r = position_.data();
  Real3 lo{-real(0.5), -real(0.5), -real(0.5)}, width{1, 1, 1};  // in fractional coordinates
  Int3 cells;
  const Real3 spacing = box.faceSpacings();
  int* cellsPtr[3] = {&cells.x, &cells.y, &cells.z};
  real* loPtr[3] = {&lo.x, &lo.y, &lo.z};
  real* widthPtr[3] = {&width.x, &width.y, &width.z};
  const real spacings[3] = {spacing.x, spacing.y, spacing.z};
  for (int d = 0; d < 3; ++d) {
    if (box.isPeriodic(d)) {
      *cellsPtr[d] = std::clamp(int(spacings[d] / cellSize), 1, 1024);
    } else {
      const real a = positionExtreme(position_, d, false, s), b = positionExtreme(position_, d, true, s);
      *loPtr[d] = a;
      *widthPtr[d] = std::max(b - a, cellSize);
      *cellsPtr[d] = std::clamp(int(*widthPtr[d] / cellSize), 1, 1024);
    }
  }
  DeviceBuffer<std::uint32_t> keys(n_);
  DeviceBuffer<int> newToOld(n_);
  std::uint32_t* key = keys.data();
  parallelFor(n_, SK_LAMBDA(int i) {
    const Real3 f = box.toFractional(r[i]);
    auto cell = [](real v, real l, real w, int n) {
      const int c = int(floor((v - l) / w * n));
      return std::uint32_t(c < 0 ? 0 : c >= n ? n - 1 : c);
    };
    key[i] = spreadBits(cell(f.x, lo.x, width.x, cells.x)) | (spreadBits(cell(f.y, lo.y, width.y, cells.y)) << 1) |
             (spreadBits(cell(f.z, lo.z, width.z, cells.z)) << 2);
  }, s);
  algorithms::iota(newToOld.data(), n_, s);
  algorithms::sortByKey(key, newToOld.data(), n_, s);

  permute(position_, newToOld, s);
  permute(image_, newToOld, s);
  permute(force_, newToOld, s);
  permute(torque_, newToOld, s);
  permute(velocity_, newToOld, s);
  permute(angularVelocity_, newToOld, s);
  permute(orientation_, newToOld, s);
  permute(radius_, newToOld, s);
  permute(type_, newToOld, s);
  permute(id_, newToOld, s);
  permute(energy_, newToOld, s);
  permute(virial_, newToOld, s);
  const int* id = id_.data();
  int* where = indexOfId_.data();
  parallelFor(n_, SK_LAMBDA(int i) { where[id[i]] = i; }, s);
  ++storageVersion_;
}

void ParticleData::wrapIntoBox(const Box& box, int strainShift) {
  Real3* r = position_.data();
  Int3* image = image_.data();
  parallelFor(n_, SK_LAMBDA(int i) {
    Int3 n = image[i];
    r[i] = box.wrapFrom(r[i], n, strainShift);
    image[i] = n;
  }, system_.stream());
}

void ParticleData::requireInside(const Box& box) const {
  if (!box.hasBottomWall() && !box.hasTopWall()) return;
  const std::vector<Real3> r = getPositions();
  for (int id = 0; id < n_; ++id) box.requireInside(r[id], id);
}

}  // namespace stokesian
