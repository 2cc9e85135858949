#pragma once
// Trajectory output as extended XYZ, read by OVITO (Lattice, pbc, Properties) and VMD (plain xyz):
//   N
//   Lattice="a1 a2 a3" pbc="T T F" Properties=species:I:1:pos:R:3:radius:R:1:orientation:R:4 Time=t Step=s
//   type x y z radius qw qx qy qz          (one line a particle, in id order)
// For open axes the lattice vector spans the particles' extent (display only).
#include <cstdint>
#include <fstream>
#include <string>

namespace stokesian {

class Box;
class ParticleData;

class Trajectory {
 public:
  enum class Mode { overwrite, append };  // append: continue the file of a resumed run
  // Writes every `every`-th step passed to write(); every >= 1.
  Trajectory(const std::string& fileName, int every = 1, Mode mode = Mode::overwrite);
  // Writes a frame if step % every == 0.
  void write(const ParticleData& particles, const Box& box, std::int64_t step, double time);
  const std::string& fileName() const { return fileName_; }

 private:
  std::string fileName_;
  std::ofstream out_;
  int every_;
};

}  // namespace stokesian
