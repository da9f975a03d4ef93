// robobim calibrated-urdf: prints the URDF with the mounts (and the gimbal
// zero offset folded into gimbal_joint) of a calibration.yaml, as `robobim
// calibrate` writes it next to the YAML. description.launch uses it when
// `calibration:=` is a .yaml file (robot_description from <param command=>).
#include "robobim/calibration/calibration_io.h"
#include "robobim/common/file_io.h"
#include "robobim/common/robot_model.h"

#include <iostream>
#include <string>

using namespace robobim;
using namespace robobim::calibration;

int main(int argc, char** argv) {
  std::string yaml, urdf;
#ifdef ROBOBIM_SOURCE_DIR
  const std::string pkg = ROBOBIM_SOURCE_DIR;
#else
  const std::string pkg = ".";
#endif
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--calibration" || a == "--urdf") && i + 1 < argc) {
      (a == "--urdf" ? urdf : yaml) = argv[++i];
    } else if (a == "-h" || a == "--help") {
      std::cout << "Usage: robobim calibrated-urdf --calibration calibration.yaml [--urdf NOMINAL.urdf]\n"
                   "Prints the calibrated URDF (the nominal one with the YAML's nav_laser and\n"
                   "gimbal_base mounts, the gimbal zero offset folded into the gimbal joint).\n";
      return 0;
    } else {
      std::cerr << "robobim calibrated-urdf: unknown or incomplete option " << a << " (--help)\n";
      return 2;
    }
  }
  if (yaml.empty()) {
    std::cerr << "robobim calibrated-urdf: --calibration FILE is required\n";
    return 2;
  }
  if (urdf.empty()) urdf = pkg + "/urdf/robobim.urdf";
  try {
    const RobotModel model = RobotModel::load(urdf, pkg + "/config/robot.yaml");
    // Strict: unknown keys and links, non-finite numbers, duplicate keys are refused.
    const CalibrationFile file = CalibrationFile::load(yaml, &model);
    if (file.empty()) throw std::runtime_error(yaml + ": no mount, offset or wheel scale in it (not a calibration.yaml?)");
    const CalibrationParameters p = fromCalibrationFile(file, CalibrationParameters::fromRobotModel(model));
    std::cout << calibratedUrdf(readFile(urdf, "URDF"), p);
  } catch (const std::exception& e) {
    std::cerr << "robobim calibrated-urdf: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
