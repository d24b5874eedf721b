// The command line end to end, as a user runs it: exit status, messages
// that name the file, line or key, and result files that are written only
// for a usable estimate and never half-written.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct CommandRun {
  int status = -1;
  std::string out, err;
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("PEMCAL_BINARY");
    binary_ = bin ? bin : "build/pemcal";
    dir_ = testing::MakeTempDir("cli");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  CommandRun Pemcal(const std::string& args) {
    const std::string out = dir_ + "/stdout.txt", err = dir_ + "/stderr.txt";
    const std::string cmd = binary_ + " " + args + " >" + out + " 2>" + err + " </dev/null";
    CommandRun r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = Read(out);
    r.err = Read(err);
    return r;
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // A complete simulated-experiment config whose paths point into dir_.
  std::string SimConfig(const std::string& extra_model_keys = "") {
    return "data:\n  path: sim.csv\n"
           "model:\n  name: accgyro\n  gravity: 9.81\n" +
           extra_model_keys +
           "simulation:\n  seed: 4\n  initial_orientation_deg: [10, -20, 0]\n"
           "  truth:\n    accelerometer:\n"
           "      gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]]\n"
           "      bias: [0.1, -0.2, 0.15]\n"
           "optimizer:\n  name: gauss_newton\n"
           "output:\n  path: result.yaml\n";
  }
  std::string binary_, dir_;
};

// The NLopt and Ceres backends are shared objects loaded when a config
// chooses them (optimizers/backend_module.h): the dynamic loader's own log
// (LD_DEBUG=libs, glibc) lists what each run loaded.
TEST_F(CliTest, BackendLibrariesAreLoadedOnlyWhenChosen) {
  const auto loaded = [&](const std::string& args) {
    const std::string log = dir_ + "/loader.txt";
    const std::string cmd =
        "LD_DEBUG=libs " + binary_ + " " + args + " >/dev/null 2>" + log + " </dev/null";
    const int raw = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << args;
    return Read(log);
  };
  const std::string list = loaded("list");
  ASSERT_NE(list.find("libyaml-cpp"), std::string::npos) << "LD_DEBUG gave no log";
  // Ceres' chain starts with glog (Ceres itself may be linked statically).
  EXPECT_EQ(list.find("libglog"), std::string::npos);
  EXPECT_EQ(list.find("libpemcal_ceres"), std::string::npos);
  EXPECT_EQ(list.find("libnlopt"), std::string::npos);
  ASSERT_EQ(Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv")
                .status,
            0);
  const std::string gn = loaded("calibrate " + dir_ + "/exp.yaml");
  EXPECT_EQ(gn.find("libglog"), std::string::npos);
  EXPECT_EQ(gn.find("libpemcal_nlopt"), std::string::npos);
  std::string ceres = SimConfig();
  ceres.replace(ceres.find("name: gauss_newton"), 18, "name: ceres");
  const std::string with_ceres = loaded("calibrate " + Write("ceres.yaml", ceres));
  EXPECT_NE(with_ceres.find("libpemcal_ceres.so"), std::string::npos);
  EXPECT_NE(with_ceres.find("libglog"), std::string::npos);
  EXPECT_EQ(with_ceres.find("libnlopt"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/result.yaml"));
}

TEST_F(CliTest, HelpAndList) {
  const CommandRun help = Pemcal("--help");
  EXPECT_EQ(help.status, 0);
  for (const char* cmd : {"calibrate", "simulate", "apply", "export", "list"}) {
    EXPECT_NE(help.out.find(cmd), std::string::npos) << cmd;
  }
  EXPECT_EQ(Pemcal("calibrate --help").status, 0);
  const CommandRun list = Pemcal("list");
  EXPECT_EQ(list.status, 0);
  EXPECT_NE(list.out.find("accgyro"), std::string::npos);
  EXPECT_NE(list.out.find("gauss_newton"), std::string::npos);
  EXPECT_EQ(Pemcal("").status, 2);  // a command is required
}

TEST_F(CliTest, SimulateCalibrateApplyEndToEnd) {
  const std::string config = Write("exp.yaml", SimConfig());
  const CommandRun sim = Pemcal("simulate " + config + " --output " + dir_ + "/sim.csv --truth " +
                                dir_ + "/truth.yaml");
  ASSERT_EQ(sim.status, 0) << sim.err;
  const CommandRun cal = Pemcal("calibrate " + config);
  ASSERT_EQ(cal.status, 0) << cal.err;
  EXPECT_NE(cal.err.find("iter"), std::string::npos);  // the iteration log
  const YAML::Node result = YAML::LoadFile(dir_ + "/result.yaml");
  const YAML::Node truth = YAML::LoadFile(dir_ + "/truth.yaml");
  EXPECT_EQ(result["pemcal_result"].as<int>(), 1);
  EXPECT_EQ(result["model"].as<std::string>(), "accgyro");
  EXPECT_EQ(result["status"].as<std::string>(), "converged");
  EXPECT_EQ(result["samples"].as<int>(), 1600);
  // Every estimate within 5 of its standard errors of the truth.
  const YAML::Node D = result["parameters"]["accelerometer"]["gain_misalignment"];
  const YAML::Node se = result["standard_errors"]["accelerometer"]["gain_misalignment"];
  const YAML::Node D_true = truth["parameters"]["accelerometer"]["gain_misalignment"];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(std::abs(D[r][c].as<double>() - D_true[r][c].as<double>()),
                5.0 * se[r][c].as<double>())
          << r << "," << c;
    }
  }
  // apply: D^-1 (y_a - b_a) for the first sample.
  const CommandRun apply = Pemcal("apply " + dir_ + "/result.yaml --data " + dir_ +
                                  "/sim.csv --output " + dir_ + "/cal.csv");
  ASSERT_EQ(apply.status, 0) << apply.err;
  std::ifstream raw(dir_ + "/sim.csv"), cal_csv(dir_ + "/cal.csv");
  std::string header, raw_line, cal_line;
  std::getline(raw, header);
  std::getline(cal_csv, header);
  EXPECT_EQ(header, "t,ax,ay,az,gx,gy,gz");
  std::getline(raw, raw_line);
  std::getline(cal_csv, cal_line);
  auto parse = [](const std::string& line) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    return v;
  };
  const auto y = parse(raw_line), z = parse(cal_line);
  Eigen::Matrix3d Dm;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Dm(r, c) = D[r][c].as<double>();
  }
  Eigen::Vector3d b;
  for (int i = 0; i < 3; ++i) b[i] = result["parameters"]["accelerometer"]["bias"][i].as<double>();
  const Eigen::Vector3d expected = Dm.inverse() * (Eigen::Vector3d(y[1], y[2], y[3]) - b);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(z[1 + i], expected[i], 1e-9);
}

// export: the files of a format, and a bad format or result refused with
// status 2, the option or key named, and nothing written or overwritten.
TEST_F(CliTest, ExportWritesEachFormatAndRefusesBadRequests) {
  const std::string config = Write("exp.yaml", SimConfig());
  ASSERT_EQ(Pemcal("simulate " + config + " --output " + dir_ + "/sim.csv").status, 0);
  ASSERT_EQ(Pemcal("calibrate " + config).status, 0);
  const std::string result = dir_ + "/result.yaml";
  for (const char* format : {"kalibr", "openvins", "imucal"}) {
    const CommandRun r =
        Pemcal("export " + result + " --format " + format + " --output " + dir_ + "/out_" + format);
    EXPECT_EQ(r.status, 0) << format << ": " << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir_ + "/out_" + format)) << format;
  }
  const CommandRun tk = Pemcal("export " + result + " --format imu_tk --output " + dir_ + "/xsens");
  EXPECT_EQ(tk.status, 0) << tk.err;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/xsens_acc.calib"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/xsens_gyro.calib"));

  const std::string kept = Write("kept.yaml", "existing: true\n");
  const CommandRun bad = Pemcal("export " + result + " --format ros --output " + kept);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--format"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("kalibr, openvins, imu_tk, imucal"), std::string::npos) << bad.err;
  EXPECT_EQ(Read(kept), "existing: true\n");
  const std::string broken = Write("broken.yaml", "pemcal_result: 1\nmodel: accgyro\n");
  const CommandRun missing = Pemcal("export " + broken + " --format kalibr --output " + kept);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("parameters"), std::string::npos) << missing.err;
  EXPECT_EQ(Read(kept), "existing: true\n");
  EXPECT_NE(Pemcal("list").out.find("openvins"), std::string::npos);
}

TEST_F(CliTest, TypoInConfigIsNamedAndNoResultIsWritten) {
  Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv");
  const std::string config = Write("typo.yaml", SimConfig("  gravty: 9.81\n"));
  const CommandRun r = Pemcal("calibrate " + config);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("typo.yaml:6:3: unknown key 'model.gravty'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected one of:"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/result.yaml"));
}

TEST_F(CliTest, WrongTypeAndRangeAreReportedTogether) {
  const std::string config =
      Write("bad.yaml", SimConfig("  motion_accel_sigma: fast\n  stationary: {window_s: -1}\n"));
  const CommandRun r = Pemcal("calibrate " + config);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("2 problems"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("key 'model.motion_accel_sigma': expected a number"), std::string::npos);
  EXPECT_NE(r.err.find("key 'model.stationary.window_s': value -1 is out of range"),
            std::string::npos)
      << r.err;
}

TEST_F(CliTest, MissingColumnIsNamedAndAnExistingResultIsLeftIntact) {
  const std::string log = Write("broken.csv", "t,ax,ay,az,gx,gy\n0,0,0,9.8,0,0\n");
  const std::string result = Write("result.yaml", "old result\n");
  const CommandRun r = Pemcal("calibrate " + Write("exp.yaml", SimConfig()) + " --data " + log);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("broken.csv:1: missing column(s) gz"), std::string::npos) << r.err;
  EXPECT_EQ(Read(result), "old result\n");
  // No temporary file is left behind either.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    files += e.path().filename().string().find(".tmp.") != std::string::npos;
  }
  EXPECT_EQ(files, 0);
}

TEST_F(CliTest, LogInGWhileConfigSaysSiIsExplained) {
  std::string text = "t,ax,ay,az,gx,gy,gz\n";
  for (int k = 0; k < 300; ++k) {
    text += std::to_string(0.01 * k) + ",0.01,-0.02," + std::to_string(1.0 + 0.001 * (k % 3)) +
            ",0.001,0,0\n";
  }
  const std::string log = Write("in_g.csv", text);
  const CommandRun r = Pemcal("calibrate " + Write("exp.yaml", SimConfig()) + " --data " + log);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("set data.units.accelerometer: g"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/result.yaml"));
}

TEST_F(CliTest, UnwritableOutputFailsBeforeWork) {
  Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv");
  std::filesystem::create_directories(dir_ + "/ro");
  std::filesystem::permissions(
      dir_ + "/ro", std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  const bool root = ::geteuid() == 0;  // root may write anywhere; use /proc then
  const std::string target = root ? "/proc/pemcal_result.yaml" : dir_ + "/ro/result.yaml";
  const CommandRun r = Pemcal("calibrate " + dir_ + "/exp.yaml --output " + target);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(target), std::string::npos) << r.err;
}

TEST_F(CliTest, UnknownModelAndOptimizerListTheAcceptedNames) {
  const std::string config =
      Write("names.yaml",
            "data: {path: x.csv}\nmodel: {name: accgyr}\noptimizer: {name: newton}\n"
            "output: {path: r.yaml}\n");
  const CommandRun r = Pemcal("calibrate " + config);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown model 'accgyr'; expected one of: accgyro"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("unknown optimizer 'newton'; expected one of:"), std::string::npos) << r.err;
}

// A fit that stops before it converges: the result is written with its
// status and scaled gradient, without standard errors or a verdict, the
// reason is on stderr, and the exit status is the documented one.
TEST_F(CliTest, UnconvergedFitsHaveTheirOwnStatusAndNoVerdict) {
  Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv");
  struct Case {
    const char* optimizer;
    int exit_status;
    const char* status;
  };
  const Case cases[] = {
      {"optimizer:\n  name: gauss_newton\n  max_iterations: 1\n", 4, "max_iterations"},
      // Any step lowering the cost by less than |cost| counts as no progress.
      {"optimizer:\n  name: gauss_newton\n  function_tolerance: 1\n  stall_iterations: 1\n",
       5,
       "stalled"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.status);
    std::string config = SimConfig();
    config.replace(config.find("optimizer:\n  name: gauss_newton\n"),
                   std::string("optimizer:\n  name: gauss_newton\n").size(),
                   c.optimizer);
    const CommandRun r = Pemcal("calibrate " + Write("unconverged.yaml", config));
    EXPECT_EQ(r.status, c.exit_status) << r.err;
    EXPECT_NE(r.err.find("warning: the fit did not converge (" + std::string(c.status) + ")"),
              std::string::npos)
        << r.err;
    const YAML::Node result = YAML::LoadFile(dir_ + "/result.yaml");
    EXPECT_EQ(result["status"].as<std::string>(), c.status);
    EXPECT_GT(result["scaled_gradient"].as<double>(),
              result["scaled_gradient_tolerance"].as<double>());
    EXPECT_FALSE(result["identifiability"]["identifiable"].as<bool>());
    EXPECT_FALSE(result["identifiability"]["assessed"].as<bool>());
    EXPECT_EQ(result["standard_errors"].size(), 0u);
    std::filesystem::remove(dir_ + "/result.yaml");
  }
}

// Sandwich standard errors: reported for a robust fit (its bread the
// derivative of the refrozen gradient) and, on request, for a plain one (its
// bread the Fisher information); absent otherwise. Same nesting and shapes
// as standard_errors, positive and finite.
TEST_F(CliTest, SandwichStandardErrorsForRobustFitsAndOnRequest) {
  Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv");
  struct Case {
    std::string model_keys, output_keys, bread;
  };
  const Case cases[] = {
      {"", "", ""},
      {"", "  sandwich_standard_errors: true\n", "fisher"},
      {"  robust: {loss: student_t, dof: 4}\n", "", "refrozen_gradient"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.bread.empty() ? "plain" : c.bread);
    std::string config = SimConfig(c.model_keys);
    config.replace(config.find("  path: result.yaml\n"),
                   std::string("  path: result.yaml\n").size(),
                   "  path: result.yaml\n" + c.output_keys);
    const CommandRun r = Pemcal("calibrate " + Write("sandwich.yaml", config));
    ASSERT_EQ(r.status, 0) << r.err;
    const YAML::Node result = YAML::LoadFile(dir_ + "/result.yaml");
    if (c.bread.empty()) {
      EXPECT_FALSE(result["standard_errors_sandwich"]);
      continue;
    }
    EXPECT_EQ(result["uncertainty"]["sandwich_bread"].as<std::string>(), c.bread);
    const YAML::Node fisher = result["standard_errors"]["accelerometer"]["gain_misalignment"];
    const YAML::Node sandwich =
        result["standard_errors_sandwich"]["accelerometer"]["gain_misalignment"];
    ASSERT_TRUE(sandwich.IsSequence());
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        const double se = sandwich[i][j].as<double>();
        EXPECT_GT(se, 0.0);
        // Same order as the Fisher standard errors on a log the model fits.
        EXPECT_LT(se, 3.0 * fisher[i][j].as<double>());
        EXPECT_GT(se, fisher[i][j].as<double>() / 3.0);
      }
    }
  }
}

// No usable estimate (the cost cannot be evaluated at the start): status 6,
// and an existing result stays as it was.
TEST_F(CliTest, NumericalFailureWritesNothing) {
  Pemcal("simulate " + Write("exp.yaml", SimConfig()) + " --output " + dir_ + "/sim.csv");
  const std::string result = Write("result.yaml", "old result\n");
  const std::string config =
      Write("huge.yaml",
            SimConfig("  initial:\n    accelerometer:\n      gain_misalignment: "
                      "[[1e200, 0, 0], [0, 1e200, 0], [0, 0, 1e200]]\n"));
  const CommandRun r = Pemcal("calibrate " + config);
  EXPECT_EQ(r.status, 6) << r.err;
  EXPECT_NE(r.err.find("no usable estimate: numerical_failure"), std::string::npos) << r.err;
  EXPECT_EQ(Read(result), "old result\n");
}

}  // namespace
}  // namespace pemcal
