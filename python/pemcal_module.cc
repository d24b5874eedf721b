// The compiled half of the Python module `pemcal` (python/pemcal/__init__.py
// is the other half, and the documented API): the commands of the program
// on files, logs as numpy arrays, results as Python objects with the names
// of the result YAML. pemcal::Error becomes pemcal.Error (a ValueError)
// with the same message; the GIL is released while a calibration runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <yaml-cpp/yaml.h>

#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "framework/error.h"
#include "framework/sequence.h"

namespace py = pybind11;

namespace pemcal {
namespace {

// A YAML scalar as the Python value it reads as: int, float, bool, None or str.
py::object ScalarToPython(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return py::str(text);  // quoted in the file: a string
  if (text == "true" || text == "false") return py::bool_(text == "true");
  if (text == "null" || text == "~" || text.empty()) return py::none();
  long long i;
  if (YAML::convert<long long>::decode(node, i) && text.find_first_of(".eE") == std::string::npos) {
    return py::int_(i);
  }
  double d;
  if (YAML::convert<double>::decode(node, d)) return py::float_(d);
  return py::str(text);
}

py::object YamlToPython(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      py::dict out;
      for (const auto& kv : node) out[py::str(kv.first.Scalar())] = YamlToPython(kv.second);
      return std::move(out);
    }
    case YAML::NodeType::Sequence: {
      py::list out;
      for (const auto& item : node) out.append(YamlToPython(item));
      return std::move(out);
    }
    case YAML::NodeType::Scalar:
      return ScalarToPython(node);
    default:
      return py::none();
  }
}

py::array_t<double> Columns(const std::vector<Eigen::Vector3d>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
  auto m = a.mutable_unchecked<2>();
  for (size_t k = 0; k < v.size(); ++k) {
    for (int i = 0; i < 3; ++i) m(k, i) = v[k][i];
  }
  return a;
}

py::dict LogToPython(const Sequence& s) {
  py::dict out;
  out["t"] = py::array_t<double>(static_cast<py::ssize_t>(s.t.size()), s.t.data());
  out["acc"] = Columns(s.acc);
  out["gyro"] = Columns(s.gyro);
  if (s.has_magnetometer()) out["mag"] = Columns(s.mag);
  return out;
}

// config_text: the config itself (a dict's JSON), config_path then only its
// name in messages; without require_output_path, output.path may be left out
// and the result is only returned.
py::dict PyCalibrate(const std::string& config_path,
                     std::optional<std::string> data_path,
                     std::optional<std::string> output_path,
                     std::optional<int> threads,
                     std::optional<std::string> config_text,
                     bool require_output_path,
                     bool log_from_arrays) {
  CalibrateRequest request;
  request.log_has_pemcal_columns = log_from_arrays;
  request.config_path = config_path;
  request.config_text = std::move(config_text);
  request.require_output_path = require_output_path;
  request.data_path = std::move(data_path);
  request.output_path = std::move(output_path);
  request.threads = threads;
  std::ostringstream log;
  CalibrationOutcome out;
  {
    py::gil_scoped_release release;
    out = pemcal::Calibrate(request, &log);
  }
  py::dict r;
  r["result"] = YamlToPython(YAML::Load(out.result_yaml));
  r["exit_status"] = CalibrationExitStatus(out);
  r["log"] = log.str();
  return r;
}

// The log is read as `pemcal apply` reads it: in the units (and, for a file,
// the columns) the calibration used, the result's data_format.
py::dict PyApply(const std::string& result_path,
                 const std::string& data_path,
                 bool log_from_arrays) {
  const ConfigNode result = ConfigNode::LoadFile(result_path);
  const auto plugin = ResultModel(result);
  const ConfigNode parameters = result.Section("parameters");
  const LoadOptions load = ResultDataFormat(result, std::nullopt, !log_from_arrays);
  return LogToPython(plugin->Apply(parameters, LoadSequence(data_path, load)));
}

py::tuple PySimulate(const std::string& config_path,
                     const std::string& log_path,
                     const std::string& truth_path,
                     std::optional<std::uint64_t> seed) {
  SimulateRequest request;
  request.config_path = config_path;
  request.output_path = log_path;
  request.truth_path = truth_path;
  request.seed = seed;
  std::ostringstream log;
  SimulateCommand(request, &log);
  LoadOptions load;
  return py::make_tuple(LogToPython(LoadSequence(log_path, load)),
                        YamlToPython(YAML::LoadFile(truth_path)));
}

py::dict PyLoadLog(const std::string& path) {
  LoadOptions load;
  return LogToPython(LoadSequence(path, load));
}

}  // namespace
}  // namespace pemcal

PYBIND11_MODULE(_pemcal, m) {
  m.doc() = "compiled part of pemcal (see pemcal.__init__)";
  py::register_exception<pemcal::Error>(m, "Error", PyExc_ValueError);
  m.def("calibrate",
        &pemcal::PyCalibrate,
        py::arg("config_path"),
        py::arg("data_path") = py::none(),
        py::arg("output_path") = py::none(),
        py::arg("threads") = py::none(),
        py::arg("config_text") = py::none(),
        py::arg("require_output_path") = true,
        py::arg("log_from_arrays") = false);
  m.def("apply",
        &pemcal::PyApply,
        py::arg("result_path"),
        py::arg("data_path"),
        py::arg("log_from_arrays") = false);
  m.def("simulate",
        &pemcal::PySimulate,
        py::arg("config_path"),
        py::arg("log_path"),
        py::arg("truth_path"),
        py::arg("seed") = py::none());
  m.def("load_log", &pemcal::PyLoadLog, py::arg("path"));
  m.def("yaml_to_python",
        [](const std::string& text) { return pemcal::YamlToPython(YAML::Load(text)); });
}
