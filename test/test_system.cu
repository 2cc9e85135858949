// System: command-line options of a user's main (seed, typed options, choices, typos).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/System.h"
#include "utils/Error.h"
#include "ErrorTesting.h"

using namespace stokesian;
using stokesian::testing::messageOf;

namespace {
// A System built from the given arguments (after the program name), logging warnings only.
System systemWith(std::vector<std::string> arguments) {
  arguments.insert(arguments.begin(), {"program", "--log-level", "warning"});
  std::vector<char*> argv;
  for (std::string& a : arguments) argv.push_back(a.data());
  return System(int(argv.size()), argv.data());
}
}  // namespace

TEST(System, ReadsTypedOptionsAndLeavesDefaults) {
  const System s = systemWith({"--seed", "77", "--steps", "12", "--dt", "0.25", "--geometry", "slit"});
  EXPECT_EQ(s.seed(), 77u);
  EXPECT_EQ(s.option("--steps", 1L), 12L);
  EXPECT_EQ(s.option("--steps", 1), 12);
  EXPECT_DOUBLE_EQ(s.option("--dt", 1.0), 0.25);
  EXPECT_EQ(s.option("--geometry", "wall"), "slit");
  EXPECT_EQ(s.option("--geometry", "wall", {"wall", "slit"}), "slit");
  EXPECT_EQ(s.option("--absent", "fallback"), "fallback");
  EXPECT_EQ(s.option("--absent", 3), 3);
  EXPECT_EQ(s.option("--absent", std::vector<double>{0.5}), std::vector<double>{0.5});
  EXPECT_NO_THROW(s.requireOnlyOptions({"--steps", "--dt", "--geometry"}));
  const System lists = systemWith({"--phi", "0.1,0.45,1e-3"});
  EXPECT_EQ(lists.option("--phi", std::vector<double>{}), (std::vector<double>{0.1, 0.45, 1e-3}));
}

TEST(System, RejectsBadValuesNamingThem) {
  const System s = systemWith({"--steps", "12x", "--geometry", "slab", "--tpyo", "1"});
  EXPECT_NE(messageOf([&] { (void)s.option("--steps", 1L); }).find("'12x' for --steps"), std::string::npos);
  const std::string choice = messageOf([&] { (void)s.option("--geometry", "wall", {"wall", "slit"}); });
  EXPECT_NE(choice.find("'slab'"), std::string::npos) << choice;
  EXPECT_NE(choice.find("wall, slit"), std::string::npos) << choice;
  EXPECT_NE(messageOf([&] { s.requireOnlyOptions({"--steps", "--geometry"}); }).find("--tpyo"), std::string::npos);
  const System lists = systemWith({"--phi", "0.1,x2"});
  EXPECT_NE(messageOf([&] { (void)lists.option("--phi", std::vector<double>{}); }).find("\"x2\""), std::string::npos);
  const System twice = systemWith({"--peclet", "10", "--steps", "3", "--peclet", "20"});
  EXPECT_NE(messageOf([&] { twice.requireOnlyOptions({"--peclet", "--steps"}); }).find("'--peclet' given twice ('10' and '20')"),
            std::string::npos);
}
