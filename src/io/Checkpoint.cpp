#include "io/Checkpoint.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <vector>

#include "core/ParticleData.h"
#include "core/System.h"
#include "Integrator/Integrator.h"
#include "utils/Error.h"

namespace stokesian {

namespace {

const char* const kHeader = "stokesian-checkpoint 1\n";

// The box as saved: enough to check that a resuming run uses the same geometry.
struct SavedBox {
  double length[3];
  std::uint8_t periodic[3], sheared, bottomWall, topWall;
  double zBottom, zTop;
};

SavedBox saved(const Box& box) {
  const Real3 L = box.lengths();
  SavedBox b{};
  b.length[0] = L.x, b.length[1] = L.y, b.length[2] = L.z;
  for (int axis = 0; axis < 3; ++axis) b.periodic[axis] = box.isPeriodic(axis);
  b.sheared = box.isSheared(), b.bottomWall = box.hasBottomWall(), b.topWall = box.hasTopWall();
  b.zBottom = box.hasBottomWall() ? double(box.zBottom()) : 0.0;
  b.zTop = box.hasTopWall() ? double(box.zTop()) : 0.0;
  return b;
}

// Equal to the 1e-6 relative rounding that separates a float from a double set-up.
bool close(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)); }

class Writer {
 public:
  explicit Writer(const std::string& fileName) : fileName_(fileName), out_(fileName, std::ios::binary) {
    require(out_.good(), "saveCheckpoint: cannot open '", fileName, "' for writing");
  }
  template <class T>
  void put(const T& value) { out_.write(reinterpret_cast<const char*>(&value), sizeof value); }
  template <class T>
  void put(const std::vector<T>& values) {
    out_.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(T)));
  }
  void text(const char* s) { out_ << s; }
  void close() {
    out_.close();
    require(!out_.fail(), "saveCheckpoint: writing '", fileName_, "' failed");
  }

 private:
  std::string fileName_;
  std::ofstream out_;
};

class Reader {
 public:
  explicit Reader(const std::string& fileName) : fileName_(fileName), in_(fileName, std::ios::binary) {
    require(in_.good(), "loadCheckpoint: cannot open '", fileName, "'");
  }
  template <class T>
  T get() {
    T value{};
    read(&value, sizeof value);
    return value;
  }
  template <class T>
  std::vector<T> get(std::size_t count) {
    std::vector<T> values(count);
    read(values.data(), count * sizeof(T));
    return values;
  }
  std::string line() {
    std::string s;
    std::getline(in_, s);
    return s + '\n';
  }
  const std::string& fileName() const { return fileName_; }

 private:
  void read(void* target, std::size_t bytes) {
    in_.read(static_cast<char*>(target), std::streamsize(bytes));
    require(std::size_t(in_.gcount()) == bytes, "loadCheckpoint: '", fileName_, "' is truncated");
  }
  std::string fileName_;
  std::ifstream in_;
};

}  // namespace

void saveCheckpoint(const std::string& fileName, const ParticleData& particles, const Integrator& integrator) {
  const SimulationState& s = integrator.state();
  const int n = particles.size();
  const std::vector<Real3> r = particles.getPositions();
  const std::vector<Int3> image = particles.getImages();
  const std::vector<Quaternion> q = particles.getOrientations();
  const std::vector<real> a = particles.getRadii();
  const std::vector<int> type = particles.getTypes();
  std::vector<double> positions(3 * std::size_t(n)), orientations(4 * std::size_t(n)), radii(n);
  std::vector<std::int32_t> images(3 * std::size_t(n)), types(n);
  for (int i = 0; i < n; ++i) {
    positions[3 * i] = r[i].x, positions[3 * i + 1] = r[i].y, positions[3 * i + 2] = r[i].z;
    images[3 * i] = image[i].x, images[3 * i + 1] = image[i].y, images[3 * i + 2] = image[i].z;
    orientations[4 * i] = q[i].w, orientations[4 * i + 1] = q[i].x;
    orientations[4 * i + 2] = q[i].y, orientations[4 * i + 3] = q[i].z;
    radii[i] = a[i], types[i] = type[i];
  }
  const std::string temporary = fileName + ".partial";
  Writer out(temporary);
  out.text(kHeader);
  out.put(std::int64_t(n));
  out.put(std::uint64_t(particles.system().seed()));
  out.put(std::int64_t(s.step));
  out.put(double(s.time));
  out.put(double(s.box.strain()));
  out.put(saved(s.box));
  out.put(positions);
  out.put(images);
  out.put(orientations);
  out.put(radii);
  out.put(types);
  out.close();
  require(std::rename(temporary.c_str(), fileName.c_str()) == 0, "saveCheckpoint: cannot rename '", temporary,
          "' to '", fileName, "'");
}

void loadCheckpoint(const std::string& fileName, ParticleData& particles, Integrator& integrator) {
  Reader in(fileName);
  require(in.line() == kHeader, "loadCheckpoint: '", fileName, "' is not a Stokesian checkpoint (version 1)");
  const auto n = in.get<std::int64_t>();
  require(n == particles.size(), "loadCheckpoint: '", fileName, "' holds ", n, " particles, this run has ",
          particles.size());
  const auto seed = in.get<std::uint64_t>();
  require(seed == particles.system().seed(), "loadCheckpoint: '", fileName, "' was written with seed ", seed,
          ", this run has seed ", particles.system().seed(), " (pass --seed ", seed,
          " to continue its Brownian noise)");
  const auto step = in.get<std::int64_t>();
  const auto time = in.get<double>();
  const auto strain = in.get<double>();
  const SavedBox box = in.get<SavedBox>(), current = saved(integrator.state().box);
  bool sameBox = box.sheared == current.sheared && box.bottomWall == current.bottomWall &&
                 box.topWall == current.topWall && close(box.zBottom, current.zBottom) && close(box.zTop, current.zTop);
  for (int axis = 0; axis < 3; ++axis)
    sameBox = sameBox && box.periodic[axis] == current.periodic[axis] && close(box.length[axis], current.length[axis]);
  require(sameBox, "loadCheckpoint: '", fileName, "' was saved in a box of lengths (", box.length[0], ", ",
          box.length[1], ", ", box.length[2], "), periodic ", int(box.periodic[0]), int(box.periodic[1]),
          int(box.periodic[2]), ", sheared ", int(box.sheared), ", walls ", int(box.bottomWall), int(box.topWall),
          "; this run's box is ", integrator.state().box.describe());
  const std::size_t count = std::size_t(n);
  const auto positions = in.get<double>(3 * count);
  const auto images = in.get<std::int32_t>(3 * count);
  const auto orientations = in.get<double>(4 * count);
  const auto radii = in.get<double>(count);
  const auto types = in.get<std::int32_t>(count);
  const std::vector<real> a = particles.getRadii();
  const std::vector<int> type = particles.getTypes();
  for (std::size_t i = 0; i < count; ++i) {
    require(close(radii[i], a[i]), "loadCheckpoint: particle ", i, " has radius ", radii[i], " in '", fileName,
            "' but ", a[i], " in this run");
    require(types[i] == type[i], "loadCheckpoint: particle ", i, " has type ", types[i], " in '", fileName,
            "' but ", type[i], " in this run");
  }
  std::vector<Real3> r(count);
  std::vector<Int3> image(count);
  std::vector<Quaternion> q(count);
  for (std::size_t i = 0; i < count; ++i) {
    r[i] = {real(positions[3 * i]), real(positions[3 * i + 1]), real(positions[3 * i + 2])};
    image[i] = {images[3 * i], images[3 * i + 1], images[3 * i + 2]};
    q[i] = {real(orientations[4 * i]), real(orientations[4 * i + 1]), real(orientations[4 * i + 2]),
            real(orientations[4 * i + 3])};
  }
  particles.setPositions(r);
  particles.setImages(image);
  particles.setOrientations(q);
  integrator.resumeAt(step, time, real(strain));
}

}  // namespace stokesian
