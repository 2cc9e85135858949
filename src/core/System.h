#pragma once
// System: the run-wide context every object is built from — the random seed, the log level, the
// compute device and the stream all library work is queued on.
//
// Command line (all optional): --seed N  --device K  --log-level error|warning|info|debug.
// Unknown arguments are left for the user's program (System::arguments()).
#include <cstdint>
#include <string>
#include <vector>

#include "utils/Stream.h"

namespace stokesian {

class System {
 public:
  struct Parameters {
    std::uint64_t seed = 1234;
    int device = 0;           // CUDA device ordinal (ignored on the CPU backend)
    std::string logLevel = "info";
  };
  System() : System(Parameters{}) {}
  explicit System(const Parameters& parameters);
  System(int argc, char** argv);  // parses the options above over the defaults
  ~System();                      // waits for queued work, so nothing outlives the process' data
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  std::uint64_t seed() const { return parameters_.seed; }
  const Stream& stream() const { return stream_; }
  // "NVIDIA H100 80GB HBM3" on CUDA, "CPU (OpenMP, 16 threads)" on the CPU backend.
  const std::string& deviceName() const { return deviceName_; }
  const std::vector<std::string>& arguments() const { return unusedArguments_; }
  // The value of "--name value" among the arguments System did not consume, else `fallback`;
  // InvalidArgument if the value does not parse as the fallback's type.
  int option(const std::string& name, int fallback) const;
  long option(const std::string& name, long fallback) const;
  double option(const std::string& name, double fallback) const;
  std::string option(const std::string& name, const std::string& fallback) const;
  // A comma-separated list of numbers, "--phi 0.1,0.2" (InvalidArgument naming a bad entry).
  std::vector<double> option(const std::string& name, const std::vector<double>& fallback) const;
  // One of `choices` (InvalidArgument naming the value and the choices otherwise).
  std::string option(const std::string& name, const std::string& fallback, const std::vector<std::string>& choices) const;
  // Throws InvalidArgument naming the first argument that is not "--name value" with a name in
  // `known`, or an option given twice: call after reading the options, so that typos do not pass
  // silently.
  void requireOnlyOptions(const std::vector<std::string>& known) const;

 private:
  void initialize();
  Parameters parameters_;
  Stream stream_;
  std::string deviceName_;
  std::vector<std::string> unusedArguments_;
};

}  // namespace stokesian
