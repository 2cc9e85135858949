#include "io/Checkpoint.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "core/ParticleData.h"
#include "core/System.h"
#include "Integrator/Integrator.h"
#include "utils/Error.h"
#include "utils/Log.h"

namespace stokesian {

namespace {

const char* const kHeader = "stokesian-checkpoint 2";
constexpr std::uint32_t kByteOrderMark = 0x01020304;

// Equal to the 1e-6 relative rounding that separates a float from a double set-up.
bool close(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)); }

std::vector<double> flatten(const std::vector<Real3>& v) {
  std::vector<double> out(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[3 * i] = v[i].x, out[3 * i + 1] = v[i].y, out[3 * i + 2] = v[i].z;
  return out;
}

std::vector<Real3> unflatten(const std::vector<double>& v) {
  std::vector<Real3> out(v.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {real(v[3 * i]), real(v[3 * i + 1]), real(v[3 * i + 2])};
  return out;
}

class Writer {
 public:
  explicit Writer(const std::string& fileName) : fileName_(fileName), out_(fileName, std::ios::binary) {
    require(out_.good(), "saveCheckpoint: cannot open '", fileName, "' for writing: ", std::strerror(errno));
  }
  template <class T>
  void put(const T& value) { out_.write(reinterpret_cast<const char*>(&value), sizeof value); }
  template <class T>
  void put(const std::vector<T>& values) {
    out_.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(T)));
  }
  void bytes(const std::string& s) { out_.write(s.data(), std::streamsize(s.size())); }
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
    require(in_.good(), "loadCheckpoint: cannot open '", fileName, "': ", std::strerror(errno));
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
  std::string bytes(std::size_t count) {
    std::string s(count, '\0');
    read(s.data(), count);
    return s;
  }
  std::string line() {
    std::string s;
    std::getline(in_, s);
    return s;
  }
  bool atEnd() { return in_.peek() == std::char_traits<char>::eof(); }

 private:
  void read(void* target, std::size_t bytes) {
    in_.read(static_cast<char*>(target), std::streamsize(bytes));
    require(std::size_t(in_.gcount()) == bytes, "loadCheckpoint: '", fileName_, "' is truncated");
  }
  std::string fileName_;
  std::ifstream in_;
};

// The box, field by field (no padding in the file).
void putBox(Writer& out, const Box& box) {
  const Real3 L = box.lengths();
  for (double length : {double(L.x), double(L.y), double(L.z)}) out.put(length);
  for (bool flag : {box.isPeriodic(0), box.isPeriodic(1), box.isPeriodic(2), box.isSheared(), box.hasBottomWall(),
                    box.hasTopWall()})
    out.put(std::uint8_t(flag));
  out.put(box.hasBottomWall() ? double(box.zBottom()) : 0.0);
  out.put(box.hasTopWall() ? double(box.zTop()) : 0.0);
}

// Throws unless the saved box is this run's, naming the first field that differs.
void requireSameBox(Reader& in, const Box& box, const std::string& fileName) {
  const Real3 L = box.lengths();
  const double length[3] = {L.x, L.y, L.z};
  const char* axis = "xyz";
  for (int k = 0; k < 3; ++k) {
    const double saved = in.get<double>();
    require(close(saved, length[k]), "loadCheckpoint: '", fileName, "' was saved in a box of length ", saved,
            " along ", axis[k], ", this run's is ", length[k], " (", box.describe(), ")");
  }
  const char* names[6] = {"periodic in x", "periodic in y", "periodic in z", "sheared (Lees–Edwards)", "bottom wall",
                          "top wall"};
  const bool flags[6] = {box.isPeriodic(0), box.isPeriodic(1), box.isPeriodic(2), box.isSheared(),
                         box.hasBottomWall(), box.hasTopWall()};
  for (int k = 0; k < 6; ++k) {
    const bool saved = in.get<std::uint8_t>() != 0;
    require(saved == flags[k], "loadCheckpoint: '", fileName, "' was saved in a box ", saved ? "" : "not ", names[k],
            ", this run's box is ", flags[k] ? "" : "not ", names[k], " (", box.describe(), ")");
  }
  const double zBottom = in.get<double>(), zTop = in.get<double>();
  require(!box.hasBottomWall() || close(zBottom, box.zBottom()), "loadCheckpoint: '", fileName,
          "' has the bottom wall at z = ", zBottom, ", this run at ", box.zBottom());
  require(!box.hasTopWall() || close(zTop, box.zTop()), "loadCheckpoint: '", fileName, "' has the top wall at z = ",
          zTop, ", this run at ", box.zTop());
}

void warnIfChanged(const char* what, double saved, double now, const std::string& fileName) {
  if (!close(saved, now))
    log(LogLevel::Warning, "loadCheckpoint: '", fileName, "' was saved with ", what, " = ", saved,
        "; the resumed run uses ", now);
}

}  // namespace

void saveCheckpoint(const std::string& fileName, const ParticleData& particles, const Integrator& integrator,
                    const std::string& userData) {
  const SimulationState& s = integrator.state();
  const int n = particles.size();
  const std::vector<Int3> image = particles.getImages();
  const std::vector<Quaternion> q = particles.getOrientations();
  const std::vector<real> a = particles.getRadii();
  const std::vector<int> type = particles.getTypes();
  std::vector<double> orientations(4 * std::size_t(n)), radii(a.begin(), a.end());
  std::vector<std::int32_t> images(3 * std::size_t(n)), types(type.begin(), type.end());
  for (int i = 0; i < n; ++i) {
    images[3 * i] = image[i].x, images[3 * i + 1] = image[i].y, images[3 * i + 2] = image[i].z;
    orientations[4 * i] = q[i].w, orientations[4 * i + 1] = q[i].x;
    orientations[4 * i + 2] = q[i].y, orientations[4 * i + 3] = q[i].z;
  }
  const std::string temporary = fileName + ".partial";
  Writer out(temporary);
  out.bytes(std::string(kHeader) + "\n");
  out.put(kByteOrderMark);
  out.put(std::int64_t(n));
  out.put(std::uint64_t(particles.system().seed()));
  out.put(std::int64_t(s.step));
  for (double value : {s.time, double(s.box.strain()), double(s.timeStep), double(s.temperature),
                       double(s.viscosity), double(s.shearRate)})
    out.put(value);
  putBox(out, s.box);
  out.put(flatten(particles.getPositions()));
  out.put(images);
  out.put(orientations);
  out.put(flatten(particles.getVelocities()));
  out.put(flatten(particles.getAngularVelocities()));
  out.put(radii);
  out.put(types);
  out.put(std::uint64_t(userData.size()));
  out.bytes(userData);
  out.close();
  require(std::rename(temporary.c_str(), fileName.c_str()) == 0, "saveCheckpoint: cannot rename '", temporary,
          "' to '", fileName, "': ", std::strerror(errno));
}

std::string loadCheckpoint(const std::string& fileName, ParticleData& particles, Integrator& integrator) {
  Reader in(fileName);
  const std::string header = in.line();
  require(header == kHeader, "loadCheckpoint: '", fileName, "' starts with '", header.substr(0, 40), "', not '",
          kHeader, "' (not a Stokesian checkpoint of this version)");
  const auto mark = in.get<std::uint32_t>();
  require(mark == kByteOrderMark, "loadCheckpoint: '", fileName,
          "' was written on a machine of the other byte order (mark ", mark, ")");
  const auto n = in.get<std::int64_t>();
  require(n == particles.size(), "loadCheckpoint: '", fileName, "' holds ", n, " particles, this run has ",
          particles.size());
  const auto seed = in.get<std::uint64_t>();
  require(seed == particles.system().seed(), "loadCheckpoint: '", fileName, "' was written with seed ", seed,
          ", this run has seed ", particles.system().seed(), " (pass --seed ", seed,
          " to continue its Brownian noise)");
  const auto step = in.get<std::int64_t>();
  const auto time = in.get<double>(), strain = in.get<double>();
  const SimulationState& now = integrator.state();
  warnIfChanged("time step dt", in.get<double>(), now.timeStep, fileName);
  warnIfChanged("temperature kT", in.get<double>(), now.temperature, fileName);
  warnIfChanged("viscosity", in.get<double>(), now.viscosity, fileName);
  warnIfChanged("shear rate", in.get<double>(), now.shearRate, fileName);
  requireSameBox(in, now.box, fileName);
  const std::size_t count = std::size_t(n);
  const auto positions = in.get<double>(3 * count);
  const auto images = in.get<std::int32_t>(3 * count);
  const auto orientations = in.get<double>(4 * count);
  const auto velocities = in.get<double>(3 * count), angularVelocities = in.get<double>(3 * count);
  const auto radii = in.get<double>(count);
  const auto types = in.get<std::int32_t>(count);
  const std::string userData = in.bytes(std::size_t(in.get<std::uint64_t>()));
  require(in.atEnd(), "loadCheckpoint: '", fileName, "' has bytes after its end (not written by saveCheckpoint)");
  const std::vector<real> a = particles.getRadii();
  const std::vector<int> type = particles.getTypes();
  for (std::size_t i = 0; i < count; ++i) {
    require(close(radii[i], a[i]), "loadCheckpoint: particle ", i, " has radius ", radii[i], " in '", fileName,
            "' but ", a[i], " in this run");
    require(types[i] == type[i], "loadCheckpoint: particle ", i, " has type ", types[i], " in '", fileName,
            "' but ", type[i], " in this run");
  }
  std::vector<Int3> image(count);
  std::vector<Quaternion> q(count);
  for (std::size_t i = 0; i < count; ++i) {
    image[i] = {images[3 * i], images[3 * i + 1], images[3 * i + 2]};
    q[i] = {real(orientations[4 * i]), real(orientations[4 * i + 1]), real(orientations[4 * i + 2]),
            real(orientations[4 * i + 3])};
  }
  particles.setPositions(unflatten(positions));
  particles.setImages(image);
  particles.setOrientations(q);
  particles.setVelocities(unflatten(velocities));
  particles.setAngularVelocities(unflatten(angularVelocities));
  integrator.resumeAt(step, time, real(strain));
  return userData;
}

}  // namespace stokesian
