#include "io/Trajectory.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "core/Box.h"
#include "core/ParticleData.h"
#include "utils/Error.h"

namespace stokesian {

Trajectory::Trajectory(const std::string& fileName, int every, Mode mode)
    : fileName_(fileName), out_(fileName, mode == Mode::append ? std::ios::app : std::ios::out), every_(every) {
  require(every >= 1, "Trajectory: 'every' must be >= 1, got ", every);
  require(out_.good(), "Trajectory: cannot open '", fileName, "' for writing");
}

void Trajectory::write(const ParticleData& particles, const Box& box, std::int64_t step, double time) {
  if (step % every_ != 0) return;
  const std::vector<Real3> r = particles.getPositions();
  const std::vector<real> a = particles.getRadii();
  const std::vector<int> type = particles.getTypes();
  const std::vector<Quaternion> q = particles.getOrientations();
  // Display extent of open axes: the particles' span.
  Real3 lo{0, 0, 0}, hi{0, 0, 0};
  if (!r.empty()) lo = hi = r[0];
  for (const Real3& p : r) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const Real3 L = box.lengths();
  const real Lx = box.isPeriodic(0) ? L.x : hi.x - lo.x, Ly = box.isPeriodic(1) ? L.y : hi.y - lo.y,
             Lz = box.isPeriodic(2) ? L.z : hi.z - lo.z;
  const real originX = box.isPeriodic(0) ? -Lx / 2 - box.strain() * Ly / 2 : lo.x;
  const real originY = box.isPeriodic(1) ? -Ly / 2 : lo.y, originZ = box.isPeriodic(2) ? -Lz / 2 : lo.z;
  char line[512];
  out_ << r.size() << '\n';
  std::snprintf(line, sizeof line,
                "Lattice=\"%.9g 0 0 %.9g %.9g 0 0 0 %.9g\" Origin=\"%.9g %.9g %.9g\" pbc=\"%c %c %c\" "
                "Properties=species:I:1:pos:R:3:radius:R:1:orientation:R:4 Time=%.9g Step=%lld\n",
                Lx, box.strain() * Ly, Ly, Lz, originX, originY, originZ, box.isPeriodic(0) ? 'T' : 'F',
                box.isPeriodic(1) ? 'T' : 'F', box.isPeriodic(2) ? 'T' : 'F', time, (long long)step);
  out_ << line;
  for (std::size_t i = 0; i < r.size(); ++i) {
    std::snprintf(line, sizeof line, "%d %.7g %.7g %.7g %.7g %.7g %.7g %.7g %.7g\n", type[i], r[i].x, r[i].y, r[i].z,
                  a[i], q[i].w, q[i].x, q[i].y, q[i].z);
    out_ << line;
  }
  out_.flush();
  require(out_.good(), "Trajectory: writing '", fileName_, "' failed");
}

}  // namespace stokesian
