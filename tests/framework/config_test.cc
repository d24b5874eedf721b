// Configuration errors name the file, line, column and dotted key, and all of
// them are reported at once.
#include "framework/config.h"

#include <gtest/gtest.h>

#include "framework/error.h"

namespace pemcal {
namespace {

std::string FinishMessage(const ConfigNode& cfg) {
  try {
    cfg.Finish();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsTypedValuesWithDefaults) {
  const ConfigNode cfg = ConfigNode::LoadString(
      "model:\n  gravity: 9.8\n  free: [a, b]\n  gain: [[1,0,0],[0,2,0],[0,0,3]]\n", "t.yaml");
  const ConfigNode model = cfg.Section("model");
  EXPECT_DOUBLE_EQ(model.GetDouble("gravity", 0, 1, 30), 9.8);
  EXPECT_DOUBLE_EQ(model.GetDouble("absent", 4.5, 0, 10), 4.5);
  EXPECT_EQ(model.GetStringList("free"), (std::vector<std::string>{"a", "b"}));
  EXPECT_DOUBLE_EQ(model.GetMatrix3("gain", Eigen::Matrix3d::Zero())(2, 2), 3.0);
  EXPECT_EQ(FinishMessage(cfg), "");
}

TEST(Config, ReportsEveryProblemAtOnceWithLineAndKey) {
  const ConfigNode cfg = ConfigNode::LoadString(
      "model:\n"
      "  gravty: 9.8\n"  // line 2: typo
      "  window: abc\n"  // line 3: wrong type
      "  factor: 500\n"  // line 4: out of range
      "  mode: fast\n",  // line 5: not a choice
      "exp.yaml");
  const ConfigNode model = cfg.Section("model");
  model.GetDouble("gravity", 9.81, 1, 30);
  model.GetDouble("window", 0.5, 0, 10);
  model.GetDouble("factor", 3, 1, 100);
  model.GetChoice("mode", "slow", {"slow", "exact"});
  const std::string msg = FinishMessage(cfg);
  EXPECT_NE(msg.find("4 problems"), std::string::npos) << msg;
  EXPECT_NE(msg.find("exp.yaml:2:3: unknown key 'model.gravty'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected one of: factor, gravity, mode, window"), std::string::npos) << msg;
  EXPECT_NE(msg.find("exp.yaml:3:11: key 'model.window': expected a number"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("key 'model.factor': value 500 is out of range"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown value 'fast'; expected one of: exact, slow"), std::string::npos)
      << msg;
}

TEST(Config, SyntaxErrorNamesLineAndColumn) {
  try {
    ConfigNode::LoadString("model:\n  name: [unclosed\n", "bad.yaml");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos) << e.what();
  }
}

TEST(Config, MissingFileIsAnError) {
  EXPECT_THROW(ConfigNode::LoadFile("/nonexistent/config.yaml"), Error);
}

TEST(Config, DuplicatedKeysAreReportedWithBothPlaces) {
  const ConfigNode cfg = ConfigNode::LoadString(
      "model:\n  gravity: 9.8\n  gravity: 9.7\nmodel:\n  name: x\n", "d.yaml");
  cfg.Section("model").GetDouble("gravity", 9.81, 1, 30);
  const std::string msg = FinishMessage(cfg);
  EXPECT_NE(msg.find("d.yaml:3:3: duplicated key 'model.gravity' (first at 2:3)"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("d.yaml:4:1: duplicated key 'model' (first at 1:1)"), std::string::npos)
      << msg;
}

TEST(Config, EmptyFileIsNamed) {
  try {
    ConfigNode::LoadString("", "e.yaml");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("e.yaml: the file is empty"), std::string::npos)
        << e.what();
  }
}

TEST(Config, WrongShapeOfAMatrixIsNamed) {
  const ConfigNode cfg = ConfigNode::LoadString("gain: [[1, 0], [0, 1]]\n", "m.yaml");
  cfg.GetMatrix3("gain", Eigen::Matrix3d::Identity());
  const std::string msg = FinishMessage(cfg);
  EXPECT_NE(msg.find("key 'gain': expected a 3x3 matrix"), std::string::npos) << msg;
}

}  // namespace
}  // namespace pemcal
