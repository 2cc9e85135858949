#include "core/System.h"

#include <omp.h>

#include <algorithm>
#include <sstream>
#include <string>

#include "utils/Backend.h"
#include "utils/Error.h"
#include "utils/Log.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

System::System(const Parameters& parameters) : parameters_(parameters) { initialize(); }

System::System(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      require(i + 1 < argc, "command line: ", arg, " needs a value");
      return argv[++i];
    };
    try {
      if (arg == "--seed") parameters_.seed = std::stoull(value());
      else if (arg == "--device") parameters_.device = std::stoi(value());
      else if (arg == "--log-level") parameters_.logLevel = value();
      else unusedArguments_.push_back(arg);
    } catch (const std::logic_error& e) {
      if (dynamic_cast<const InvalidArgument*>(&e)) throw;
      throw InvalidArgument(detail::concat("command line: bad value '", argv[i], "' for ", arg));
    }
  }
  initialize();
}

namespace {
// The text after "--name" in `arguments`, or null.
const std::string* optionText(const std::vector<std::string>& arguments, const std::string& name) {
  for (std::size_t i = 0; i + 1 < arguments.size(); ++i)
    if (arguments[i] == name) return &arguments[i + 1];
  return nullptr;
}

template <class T, class Parse>
T parsedOption(const std::vector<std::string>& arguments, const std::string& name, T fallback, Parse parse) {
  const std::string* text = optionText(arguments, name);
  if (!text) return fallback;
  std::size_t used = 0;
  try {
    const T value = parse(*text, &used);
    if (used == text->size()) return value;
  } catch (const std::logic_error&) {
  }
  throw InvalidArgument(detail::concat("command line: bad value '", *text, "' for ", name));
}
}  // namespace

int System::option(const std::string& name, int fallback) const {
  return parsedOption(unusedArguments_, name, fallback,
                      [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
}
long System::option(const std::string& name, long fallback) const {
  return parsedOption(unusedArguments_, name, fallback,
                      [](const std::string& t, std::size_t* used) { return std::stol(t, used); });
}
double System::option(const std::string& name, double fallback) const {
  return parsedOption(unusedArguments_, name, fallback,
                      [](const std::string& t, std::size_t* used) { return std::stod(t, used); });
}

std::string System::option(const std::string& name, const std::string& fallback) const {
  const std::string* text = optionText(unusedArguments_, name);
  return text ? *text : fallback;
}
std::vector<double> System::option(const std::string& name, const std::vector<double>& fallback) const {
  const std::string* text = optionText(unusedArguments_, name);
  if (!text) return fallback;
  std::vector<double> values;
  std::stringstream in(*text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    require(used > 0 && used == item.size(), "option ", name, ": entry \"", item, "\" of \"", *text, "\" is not a number");
    values.push_back(v);
  }
  require(!values.empty(), "option ", name, ": empty list");
  return values;
}

std::string System::option(const std::string& name, const std::string& fallback,
                           const std::vector<std::string>& choices) const {
  const std::string value = option(name, fallback);
  if (std::find(choices.begin(), choices.end(), value) != choices.end()) return value;
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  throw InvalidArgument(detail::concat("command line: bad value '", value, "' for ", name, " (one of: ", list, ")"));
}

void System::requireOnlyOptions(const std::vector<std::string>& known) const {
  for (std::size_t i = 0; i < unusedArguments_.size(); i += 2) {
    const std::string& a = unusedArguments_[i];
    bool ok = i + 1 < unusedArguments_.size();
    ok = ok && std::find(known.begin(), known.end(), a) != known.end();
    require(ok, "command line: unknown option or missing value: '", a, "'");
    for (std::size_t j = 0; j < i; j += 2)
      require(unusedArguments_[j] != a, "command line: option '", a, "' given twice ('", unusedArguments_[j + 1],
              "' and '", unusedArguments_[i + 1], "')");
  }
}

void System::initialize() {
  logging::setLevel(logging::parseLevel(parameters_.logLevel));
#if STOKESIAN_BACKEND_CUDA
  int count = 0;
  SK_CUDA_CHECK(cudaGetDeviceCount(&count));
  require(parameters_.device >= 0 && parameters_.device < count, "System: device ",
          parameters_.device, " does not exist (", count, " CUDA devices visible)");
  SK_CUDA_CHECK(cudaSetDevice(parameters_.device));
  cudaDeviceProp properties;
  SK_CUDA_CHECK(cudaGetDeviceProperties(&properties, parameters_.device));
  deviceName_ = properties.name;
#else
  deviceName_ = detail::concat("CPU (OpenMP, ", omp_get_max_threads(), " threads)");
#endif
  stream_ = Stream::create();
  log(LogLevel::Info, "Stokesian ", STOKESIAN_VERSION, " on ", deviceName_, ", real = ",
      sizeof(real) == 4 ? "float" : "double", ", seed ", parameters_.seed);
}

System::~System() {
  try {
    stream_.synchronize();
  } catch (...) {
    // A destructor must not throw; the error was already reported where the work failed.
  }
}

}  // namespace stokesian
