// Configuration validation: each kind of bad parameter file gets a ConfigError naming the key.
#include <gtest/gtest.h>

#include "core/config.hpp"
#include "core/error.hpp"

using namespace isph;

namespace {
const char* kGood = R"(
[run]
t_end = 0.2
[ics]
problem = "sod"
[output]
dir = "out/x"
)";

std::string error_of(const std::string& text, std::vector<std::string> ov = {}) {
  try {
    Config::load_string(text, "p.toml", run_schema(), ov);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, GoodFileHasDefaults) {
  auto c = Config::load_string(kGood, "p.toml", run_schema());
  EXPECT_DOUBLE_EQ(c.get_float("run.t_end"), 0.2);
  EXPECT_EQ(c.get_string("hydro.gradients"), "integral");
  EXPECT_EQ(c.get_int("hydro.neighbours"), 32);
  EXPECT_FALSE(c.has("ics.file"));
}

TEST(Config, UnknownKey) {
  auto e = error_of(std::string(kGood) + "[hydro]\nneighbors = 40\n");
  EXPECT_NE(e.find("p.toml"), std::string::npos);
  EXPECT_NE(e.find("hydro.neighbors"), std::string::npos);
  EXPECT_NE(e.find("unknown key"), std::string::npos);
}

TEST(Config, UnknownSection) {
  EXPECT_NE(error_of(std::string(kGood) + "[hydrox]\na = 1\n").find("unknown section"), std::string::npos);
}

TEST(Config, WrongType) {
  auto e = error_of(std::string(kGood) + "[hydro]\nneighbours = \"many\"\n");
  EXPECT_NE(e.find("hydro.neighbours"), std::string::npos);
  EXPECT_NE(e.find("wrong type"), std::string::npos);
}

TEST(Config, OutOfRange) {
  auto e = error_of(std::string(kGood) + "[hydro]\nneighbours = 2\n");
  EXPECT_NE(e.find("out of range"), std::string::npos);
  EXPECT_NE(error_of(std::string(kGood) + "[hydro]\ncourant = 0\n").find("out of range"), std::string::npos);
}

TEST(Config, BadChoice) {
  auto e = error_of(std::string(kGood) + "[hydro]\ngradients = \"magic\"\n");
  EXPECT_NE(e.find("\"integral\""), std::string::npos);
}

TEST(Config, MissingRequired) {
  auto e = error_of("[run]\nt_end = 1.0\n");
  EXPECT_NE(e.find("output.dir"), std::string::npos);
  EXPECT_NE(e.find("missing required key"), std::string::npos);
}

TEST(Config, SyntaxError) {
  EXPECT_NE(error_of("[run\nt_end = 1").find("syntax"), std::string::npos);
}

TEST(Config, Overrides) {
  auto c = Config::load_string(kGood, "p.toml", run_schema(),
                               {"hydro.gradients=standard", "run.t_end=0.5", "hydro.neighbours=40"});
  EXPECT_EQ(c.get_string("hydro.gradients"), "standard");
  EXPECT_DOUBLE_EQ(c.get_float("run.t_end"), 0.5);
  EXPECT_EQ(c.get_int("hydro.neighbours"), 40);
  EXPECT_NE(error_of(kGood, {"hydro.nope=1"}).find("unknown key"), std::string::npos);
  EXPECT_NE(error_of(kGood, {"garbage"}).find("expected section.key=value"), std::string::npos);
}

TEST(Config, RoundTripThroughToml) {
  auto c = Config::load_string(kGood, "p.toml", run_schema(), {"ics.box_size=[1.0, 2.0, 3.0]"});
  auto text = c.to_toml();
  auto d = Config::load_string(text, "used.toml", run_schema());
  EXPECT_EQ(d.to_toml(), text);
  EXPECT_DOUBLE_EQ(d.get_vec3("ics.box_size").y, 2.0);
}
