// pemcal: the command line. Every command is a library function in
// apps/pemcal/commands.h; this file only binds flags and maps errors to a
// message on stderr and a non-zero exit status.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <iostream>

#include "apps/pemcal/check.h"
#include "apps/pemcal/commands.h"
#include "apps/pemcal/experiment_cli.h"
#include "framework/error.h"

int main(int argc, char** argv) {
  using namespace pemcal;
  // Per-sample vectors of a long log (megabytes each) are allocated and freed
  // several times per run; above glibc's mmap threshold each would come from
  // fresh pages, and first touches are slow on virtual machines. Keeping
  // them in the heap halves the page faults of a calibration (Xsens log:
  // 4,300 -> 2,350, 25 ms of 0.40 s). Peak memory is unchanged.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  CLI::App app{
      "pemcal: maximum-likelihood calibration of inertial sensors with an EKF "
      "prediction-error likelihood"};
  app.require_subcommand(1);

  CalibrateRequest cal;
  std::string cal_data, cal_output;
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Estimate a model's parameters from a log; writes the result YAML");
  calibrate->add_option("config", cal.config_path, "experiment YAML")->required();
  calibrate->add_option("--data", cal_data, "log file (overrides data.path)");
  calibrate->add_option(
      "--output", cal_output, "result YAML (overrides output.path; moves no other output)");
  std::string cal_report;
  calibrate->add_option("--report", cal_report, "HTML report to write (overrides output.report)");
  calibrate->add_flag("--accept-poor-fit",
                      cal.accept_poor_fit,
                      "accept a fit the misfit gate calls poor (as output.accept_poor_fit: "
                      "true): exit 0 or 3, with a warning, instead of 7");
  calibrate->footer(
      "Where each output goes (config paths relative to the config's folder):\n"
      "  result YAML           --output, else output.path (required)\n"
      "  calibrated log CSV    output.calibrated_csv (not moved by --output)\n"
      "  filtered attitude     output.orientation_csv (not moved by --output)\n"
      "  smoothed attitude     output.smoothed_orientation_csv (not moved by --output)\n"
      "  HTML report           --report, else output.report (not moved by --output)\n");
  int cal_threads = 0;
  CLI::Option* cal_threads_opt =
      calibrate
          ->add_option("--threads",
                       cal_threads,
                       "threads per evaluation (overrides optimizer.threads; default 0: one per "
                       "core); the result is the same for any")
          ->check(CLI::Range(0, 1024));

  SimulateRequest sim;
  std::string sim_truth;
  std::uint64_t sim_seed = 0;
  CLI::App* simulate =
      app.add_subcommand("simulate", "Write a simulated log and its true parameters");
  simulate->add_option("config", sim.config_path, "experiment YAML (model + simulation)")
      ->required();
  simulate->add_option("--output", sim.output_path, "log CSV to write")->required();
  simulate->add_option("--truth", sim_truth, "YAML with the true parameters");
  CLI::Option* seed_opt =
      simulate->add_option("--seed", sim_seed, "random seed (default: simulation.seed)");

  ApplyRequest apply;
  CLI::App* apply_cmd =
      app.add_subcommand("apply",
                         "Write calibrated samples in SI units (t in s): accelerometer "
                         "D^-1 (y_a - b_a) in m/s^2, gyroscope G^-1 (y_g - b_g) in rad/s (G = I "
                         "when not estimated), magnetometer D_m^-1 (y_m - o_m) (unit norm) when "
                         "calibrated");
  apply_cmd->add_option("result", apply.result_path, "result YAML of `pemcal calibrate`")
      ->required();
  apply_cmd
      ->add_option("--data",
                   apply.data_path,
                   "log CSV, read with the units and columns the calibration used (the "
                   "result's data_format)")
      ->required();
  apply_cmd->add_option("--output", apply.output_path, "calibrated CSV to write")->required();
  apply_cmd->add_option(
      "--orientation",
      apply.orientation_path,
      "also write the filtered attitude (t,qw,qx,qy,qz,sd_x_deg,...) to this CSV");
  apply_cmd->add_option("--smoothed-orientation",
                        apply.smoothed_orientation_path,
                        "also write the RTS-smoothed attitude to this CSV");
  apply_cmd
      ->add_option(
          "--orientation-frame", apply.orientation_frame, "north_west_up (default) | east_north_up")
      ->check(CLI::IsMember({"north_west_up", "east_north_up"}));
  std::string apply_config;
  CLI::Option* apply_config_opt = apply_cmd->add_option(
      "--config",
      apply_config,
      "the configuration calibrated with: its data section then says how to read the log "
      "(default: the result's data_format and reproduce.config)");

  ExportRequest exp;
  CLI::App* export_cmd = app.add_subcommand(
      "export", "Write a result in another tool's format (kalibr, openvins, imu_tk, imucal)");
  export_cmd->add_option("result", exp.result_path, "result YAML of `pemcal calibrate`")
      ->required();
  export_cmd->add_option("--format", exp.format, "kalibr | openvins | imu_tk | imucal")->required();
  export_cmd->add_option("--output", exp.output_path, "file to write")->required();
  std::string exp_topic;
  CLI::Option* exp_topic_opt = export_cmd->add_option(
      "--rostopic", exp_topic, "ROS topic the file names (kalibr, openvins; default /imu0)");

  ReportRequest rep;
  std::string rep_data, rep_config;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "Write the HTML report of a result: figures of the fit, parameters, uncertainty");
  report_cmd->add_option("result", rep.result_path, "result YAML of `pemcal calibrate`")
      ->required();
  report_cmd->add_option("--data", rep_data, "log file (default: the result's data)");
  report_cmd->add_option("--config",
                         rep_config,
                         "experiment YAML it was calibrated with (default: the result's "
                         "reproduce.config)");
  report_cmd->add_option("--output", rep.output_path, "HTML file to write")->required();

  CompareRequest cmp;
  std::string cmp_data, cmp_prefix;
  CLI::App* compare = app.add_subcommand(
      "compare", "Run several optimizer backends on one log; writes PREFIX.csv and PREFIX.md");
  compare
      ->add_option(
          "config", cmp.config_path, "experiment YAML (model, compare, and data or simulation)")
      ->required();
  compare->add_option("--data", cmp_data, "log file (overrides data.path)");
  compare->add_option(
      "--output-prefix", cmp_prefix, "prefix of the tables (overrides compare.output_prefix)");
  int cmp_threads = 0;
  CLI::Option* cmp_threads_opt =
      compare
          ->add_option("--threads",
                       cmp_threads,
                       "threads per evaluation (overrides each entry's threads; 0: one per core)")
          ->check(CLI::Range(0, 1024));

  CheckRequest chk;
  std::string chk_config, chk_output;
  CLI::App* check_cmd = app.add_subcommand(
      "check", "Test whether a stored calibration still holds for a new log of the sensor");
  check_cmd
      ->add_option(
          "result", chk.result_path, "result YAML of `pemcal calibrate` (the stored calibration)")
      ->required();
  check_cmd
      ->add_option("--data",
                   chk.data_path,
                   "the new log, read as the old calibration read its log (the result's "
                   "data_format)")
      ->required();
  check_cmd->add_option(
      "--level",
      chk.level,
      "reject when the overall p-value is below it, 0 < level < 1 (default 0.001)");
  check_cmd->add_option("--config",
                        chk_config,
                        "experiment YAML it was calibrated with (default: the result's "
                        "reproduce.config)");
  check_cmd->add_option("--output", chk_output, "YAML of the check to write");
  check_cmd->add_flag("--include-gyroscope-bias",
                      chk.include_gyroscope_bias,
                      "test gyroscope.bias too (by default reported only: MEMS gyroscope biases "
                      "change at every power-on)");
  int chk_threads = 0;
  CLI::Option* chk_threads_opt =
      check_cmd->add_option("--threads", chk_threads, "threads per evaluation (0: one per core)")
          ->check(CLI::Range(0, 1024));
  check_cmd->footer(
      "The new log is fitted with the old result's configuration and free blocks; then\n"
      "W = d^T (C_old + C_new)^-1 d (d: new - old estimate, C: inverse Fisher information) is\n"
      "compared with chi-square per block and over the sensor's calibration blocks (not\n"
      "initial_tilt, noise, magnetometer.dip_angle; gyroscope.bias only with\n"
      "--include-gyroscope-bias). Exit status: 0 accepted, 8 rejected, 2 bad input.\n");

  ExperimentCli experiment_cli(&app);  // `experiment` and `merge`

  CLI::App* list = app.add_subcommand("list", "List the models and optimizer backends");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints the usage and succeeds; any other command-line problem
    // (a missing argument, an unknown flag) is bad input: status 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (calibrate->parsed()) {
      if (!cal_data.empty()) cal.data_path = cal_data;
      if (!cal_output.empty()) cal.output_path = cal_output;
      if (!cal_report.empty()) cal.report_path = cal_report;
      if (cal_threads_opt->count() > 0) cal.threads = cal_threads;
      const CalibrationOutcome out = Calibrate(cal, &std::cerr);
      return CalibrationExitStatus(out);  // README, "Exit status"
    } else if (simulate->parsed()) {
      if (!sim_truth.empty()) sim.truth_path = sim_truth;
      if (seed_opt->count() > 0) sim.seed = sim_seed;
      SimulateCommand(sim, &std::cerr);
    } else if (apply_cmd->parsed()) {
      if (apply_config_opt->count() > 0) apply.config_path = apply_config;
      ApplyCommand(apply);
    } else if (report_cmd->parsed()) {
      if (!rep_data.empty()) rep.data_path = rep_data;
      if (!rep_config.empty()) rep.config_path = rep_config;
      ReportCommand(rep, &std::cerr);
    } else if (export_cmd->parsed()) {
      if (exp_topic_opt->count() > 0) exp.rostopic = exp_topic;
      ExportCommand(exp, &std::cerr);
    } else if (compare->parsed()) {
      if (!cmp_data.empty()) cmp.data_path = cmp_data;
      if (!cmp_prefix.empty()) cmp.output_prefix = cmp_prefix;
      if (cmp_threads_opt->count() > 0) cmp.threads = cmp_threads;
      CompareCommand(cmp, &std::cerr, &std::cout);
    } else if (check_cmd->parsed()) {
      if (!chk_config.empty()) chk.config_path = chk_config;
      if (!chk_output.empty()) chk.output_path = chk_output;
      if (chk_threads_opt->count() > 0) chk.threads = chk_threads;
      return CheckCommand(chk, &std::cerr).valid ? 0 : kExitCalibrationRejected;
    } else if (experiment_cli.parsed()) {
      return experiment_cli.Run();
    } else if (list->parsed()) {
      std::cout << ListText();
    }
  } catch (const Error& e) {
    std::cerr << "pemcal: error: " << e.what() << "\n";
    return e.exit_status();
  } catch (const std::exception& e) {
    std::cerr << "pemcal: internal error: " << e.what() << "\n";
    return 70;
  }
  return 0;
}
