#pragma once
// ParticleData: N particles resident in device memory, structure of arrays.
//
// Per particle: position (primary cell, see Box), image (lattice vectors removed by wrapping),
// force, torque, velocity, angular velocity, orientation (unit quaternion), radius, type, id;
// energy and virial on request. Arrays are in the current *storage order*, which locality sorting
// (sortByCell) changes; ids never change, and the host accessors (get*/set*) always work in
// id order, so user code never sees the storage order.
//
// Device arrays are for kernels: `positions().data()` etc. Each change of storage order bumps
// storageVersion(), which caches keyed on the order (neighbour lists) compare.
#include <cstdint>
#include <vector>

#include "core/Box.h"
#include "utils/Buffer.h"
#include "utils/Vector.h"

namespace stokesian {

class System;

// The symmetric per-particle virial W_i = -1/2 Σ_j r_ij ⊗ f_ij (units of energy; the pressure
// tensor is -(1/V) Σ_i W_i in the convention P = -σ), components xx, yy, zz, xy, xz, yz.
struct Virial {
  real xx, yy, zz, xy, xz, yz;
};

class ParticleData {
 public:
  ParticleData(System& system, int numberOfParticles);

  int size() const { return n_; }
  System& system() const { return system_; }

  // Set-up and output, in id order (element k belongs to the particle with id k).
  void setPositions(const std::vector<Real3>& positions);  // InvalidArgument on non-finite values
  void setRadii(const std::vector<real>& radii);           // InvalidArgument on radius <= 0
  void setRadii(real radius) { setRadii(std::vector<real>(n_, radius)); }
  void setTypes(const std::vector<int>& types);            // InvalidArgument on type < 0
  void setOrientations(const std::vector<Quaternion>& orientations);  // normalized on entry
  // For restarts (io/Checkpoint.h): image counts (setPositions zeroes them) and the velocities of
  // the last step (which some interactors read, e.g. lubrication).
  void setImages(const std::vector<Int3>& images);
  void setVelocities(const std::vector<Real3>& velocities);
  void setAngularVelocities(const std::vector<Real3>& angularVelocities);
  std::vector<Real3> getPositions() const;
  // Positions unwrapped by their image counts (pos + image · lattice of the current box); in an
  // unsheared box this is the continuous trajectory.
  std::vector<Real3> getUnwrappedPositions(const Box& box) const;
  std::vector<Real3> getForces() const;
  std::vector<Real3> getTorques() const;
  std::vector<Real3> getVelocities() const;
  std::vector<Real3> getAngularVelocities() const;
  std::vector<Quaternion> getOrientations() const;
  std::vector<Int3> getImages() const;
  std::vector<real> getRadii() const;
  std::vector<int> getTypes() const;
  std::vector<real> getEnergies() const;
  std::vector<Virial> getVirials() const;
  real minRadius() const;  // of all particles (synchronizes the stream)
  real maxRadius() const;
  int numberOfTypes() const { return numberOfTypes_; }

  // Device arrays in storage order.
  DeviceBuffer<Real3>& positions() { return position_; }
  DeviceBuffer<Int3>& images() { return image_; }
  DeviceBuffer<Real3>& forces() { return force_; }
  DeviceBuffer<Real3>& torques() { return torque_; }
  DeviceBuffer<Real3>& velocities() { return velocity_; }
  DeviceBuffer<Real3>& angularVelocities() { return angularVelocity_; }
  DeviceBuffer<Quaternion>& orientations() { return orientation_; }
  DeviceBuffer<real>& radii() { return radius_; }
  DeviceBuffer<int>& types() { return type_; }
  DeviceBuffer<int>& ids() { return id_; }
  DeviceBuffer<real>& energies();    // allocated on first use
  DeviceBuffer<Virial>& virials();   // allocated on first use
  const DeviceBuffer<Real3>& positions() const { return position_; }
  const DeviceBuffer<real>& radii() const { return radius_; }
  const DeviceBuffer<int>& ids() const { return id_; }

  // Reorders storage along the cells of `box` (cells of edge about cellSize, traversed in
  // Morton order) so that particles close in space are close in memory. Keeps ids.
  void sortByCell(const Box& box, real cellSize);
  std::uint64_t storageVersion() const { return storageVersion_; }
  // storageIndex[id]: where the particle with this id is stored now.
  const DeviceBuffer<int>& storageIndexOfId() const { return indexOfId_; }

  // Wraps positions into the primary cell of `box`, counting images (after a strain wrap
  // pass strainShift = the k returned by Box::setStrain, to move k·(y image) into the x image).
  void wrapIntoBox(const Box& box, int strainShift = 0);

  // Throws InvalidArgument naming the first particle outside the walls of `box`.
  void requireInside(const Box& box) const;

 private:
  void requireSize(std::size_t size, const char* what) const;

  System& system_;
  int n_;
  int numberOfTypes_ = 1;
  DeviceBuffer<Real3> position_, force_, torque_, velocity_, angularVelocity_;
  DeviceBuffer<Int3> image_;
  DeviceBuffer<Quaternion> orientation_;
  DeviceBuffer<real> radius_, energy_;
  DeviceBuffer<Virial> virial_;
  DeviceBuffer<int> type_, id_, indexOfId_;
  std::uint64_t storageVersion_ = 0;
};

}  // namespace stokesian
