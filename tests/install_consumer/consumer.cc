// Uses an installed pemcal as a library: the registered models, a log read
// by the framework, and the rotation conventions. Prints what it found and
// exits 0 when it is what the installed program has.
#include <cmath>
#include <iostream>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/rotation.h"
#include "framework/sequence.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: consumer LOG.csv\n";
    return 2;
  }
  const std::string list = pemcal::ListText();
  const pemcal::Sequence log = pemcal::LoadSequence(argv[1], pemcal::LoadOptions{});
  // Hamilton, q_nb: a quarter turn about z takes body x to navigation y.
  const Eigen::Vector3d y =
      pemcal::RotationMatrix<double>(pemcal::ExpQuat<double>(Eigen::Vector3d(0, 0, M_PI / 2))) *
      Eigen::Vector3d::UnitX();
  std::cout << "models and backends:\n" << list << "log: " << log.size() << " samples\n";
  const bool ok = list.find("accgyro") != std::string::npos &&
                  list.find("gauss_newton") != std::string::npos && log.size() > 0 &&
                  std::abs(y.y() - 1.0) < 1e-12;
  return ok ? 0 : 1;
}
