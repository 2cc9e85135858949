#pragma once
// The simulation domain: which axes are periodic, their lengths, walls, and Lees–Edwards shear.
//
// Conventions (fixed here, used everywhere):
//  * The periodic lattice is a1 = (Lx, 0, 0), a2 = (γ Ly, Ly, 0), a3 = (0, 0, Lz) with γ the
//    strain in the xy plane: the image one box up in y is shifted by +γ Ly in x. Unsheared
//    boxes have γ = 0.
//  * Positions are kept in the primary cell, whose fractional coordinates
//        s = (  (x - γ y)/Lx,  y/Ly,  z/Lz  )   (periodic axes only)
//    lie in [-1/2, 1/2). A non-periodic axis is unbounded unless walls bound it.
//  * Strain wrap: the lattice with strain γ ± Lx/Ly equals the one with γ (a2 then changes by
//    ±a1, a lattice vector), so the strain is stored with γ Ly in [-Lx/2, Lx/2), i.e.
//    γ in [-Lx/(2Ly), Lx/(2Ly)); setStrain() wraps it.
//  * Walls are planes z = zBottom (particles above it) and z = zTop (particles below it). Walls
//    require z non-periodic; shear requires x and y periodic.
// Box is a small value type copied to the device by value.
#include <string>

#include "utils/Backend.h"
#include "utils/Vector.h"

namespace stokesian {

class Box {
 public:
  // Factories. Lengths must be positive (InvalidArgument otherwise).
  static Box periodic(real L) { return periodic(L, L, L); }
  static Box periodic(real Lx, real Ly, real Lz);
  static Box periodicXY(real Lx, real Ly);  // doubly periodic, z open
  static Box open();                        // no periodic axis

  // Modifiers returning a new box.
  Box bottomWall(real z) const;
  Box topWall(real z) const;
  Box slit(real zBottom, real zTop) const { return bottomWall(zBottom).topWall(zTop); }
  Box sheared(real strain) const;  // Lees–Edwards box (x, y periodic); strain may change later

  // Strain, wrapped so that γ Ly is in [-Lx/2, Lx/2). Returns k with
  // strain_new = strain_requested - k Lx/Ly, so that callers that count images can move
  // k·(y image) into the x image (a2_requested = a2_new + k a1).
  int setStrain(real strain);
  real strain() const { return strain_; }
  bool isSheared() const { return leesEdwards_; }

  SK_HD bool isPeriodic(int axis) const { return periodic_[axis]; }
  SK_HD Real3 lengths() const { return length_; }
  SK_HD bool hasBottomWall() const { return hasBottomWall_; }
  SK_HD bool hasTopWall() const { return hasTopWall_; }
  SK_HD real zBottom() const { return zBottom_; }
  SK_HD real zTop() const { return zTop_; }

  // Fractional (lattice) coordinates of a position or displacement; non-periodic axes keep
  // their Cartesian value.
  SK_HD Real3 toFractional(Real3 r) const {
    Real3 s = r;
    if (periodic_[1]) s.y = r.y / length_.y;
    if (periodic_[0]) s.x = (r.x - strain_ * r.y) / length_.x;
    if (periodic_[2]) s.z = r.z / length_.z;
    return s;
  }
  SK_HD Real3 fromFractional(Real3 s) const {
    Real3 r = s;
    if (periodic_[1]) r.y = s.y * length_.y;
    if (periodic_[0]) r.x = s.x * length_.x + strain_ * r.y;
    if (periodic_[2]) r.z = s.z * length_.z;
    return r;
  }

  // The displacement r_ij = r_i - r_j reduced to the image with fractional coordinates in
  // [-1/2, 1/2]. For |r| below half the smallest lattice-plane spacing (minimumWidth()) it is the
  // unique nearest image, which is why cutoffs are limited to half of minimumWidth().
  SK_HD Real3 minimumImage(Real3 d) const {
    Real3 s = toFractional(d);
    if (periodic_[0]) s.x -= rint(s.x);
    if (periodic_[1]) s.y -= rint(s.y);
    if (periodic_[2]) s.z -= rint(s.z);
    return fromFractional(s);
  }

  // wrap() for a position whose image counts refer to a box whose Lees–Edwards offset differs by
  // strainShift (Integrator::boxAfterStep): image.x carried by strainShift · image.y first.
  SK_HD Real3 wrapFrom(Real3 r, Int3& image, int strainShift) const {
    image.x += strainShift * image.y;
    return wrap(r, image);
  }

  // Brings r into the primary cell; adds the number of lattice vectors removed to `image`.
  SK_HD Real3 wrap(Real3 r, Int3& image) const {
    Real3 s = toFractional(r);
    if (periodic_[0]) { const real n = floor(s.x + real(0.5)); s.x -= n; image.x += int(n); }
    if (periodic_[1]) { const real n = floor(s.y + real(0.5)); s.y -= n; image.y += int(n); }
    if (periodic_[2]) { const real n = floor(s.z + real(0.5)); s.z -= n; image.z += int(n); }
    return fromFractional(s);
  }

  // Distance between opposite faces of the primary cell along each lattice direction (the
  // largest sphere that fits has this diameter); for sheared boxes at the
  // largest strain |γ| = Lx/(2Ly), so the value holds for the whole run. Infinite for
  // non-periodic axes.
  Real3 faceSpacings() const;
  real minimumWidth() const;

  // Throws InvalidArgument if a pair cutoff `cutoff` (from `who`) exceeds half the face spacing
  // of a periodic axis (the minimum image would then miss interactions).
  void requireCutoffFits(real cutoff, const std::string& who) const;
  // Throws InvalidArgument naming the particle if the position is outside the walls.
  void requireInside(Real3 r, int particleId) const;

  std::string describe() const;

 private:
  Real3 length_{0, 0, 0};
  bool periodic_[3] = {false, false, false};
  real strain_ = 0;
  bool leesEdwards_ = false;
  bool hasBottomWall_ = false, hasTopWall_ = false;
  real zBottom_ = 0, zTop_ = 0;
};

}  // namespace stokesian
