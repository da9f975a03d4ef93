// robobim ripley: Ripley's K and L of points in a window.
#include "robobim/quality/ripley.h"
#include "tool_util.h"

#include <fstream>

using namespace robobim;

namespace {
void usage(std::ostream& os) {
  os << "Usage: robobim ripley --input POINTS.csv --window XMIN,XMAX,YMIN,YMAX[,ZMIN,ZMAX]\n"
        "                      --radii R1,R2,... [--mode none|translation|ripley] [--area A]\n\n"
        "Ripley's K and L of the points (CSV rows x,y, or x,y,z with a 3D window) and prints\n"
        "{\"radii\": [...], \"K\": [...], \"L\": [...]}. 2D values follow astropy's\n"
        "RipleysKEstimator term for term (mode none, translation or ripley); 3D supports none\n"
        "and translation, with L = cbrt(3K / (4 pi)). --area (or volume in 3D) defaults to the\n"
        "window's. A first line that is not numbers is taken as a header; '#' starts a comment.\n";
}
}  // namespace

int main(int argc, char** argv) {
  std::string input, window_s, radii_s, mode_s = "none";
  double area = 0;
  try {
    for (cli::Args args(argc, argv); args.next();) {
      if (args.help()) {
        usage(std::cout);
        return 0;
      } else if (args.is("--input")) input = args.value();
      else if (args.is("--window")) window_s = args.value();
      else if (args.is("--radii")) radii_s = args.value();
      else if (args.is("--mode")) mode_s = args.value();
      else if (args.is("--area")) area = args.number();
      else args.unknown();
    }
    if (input.empty() || window_s.empty() || radii_s.empty())
      throw std::invalid_argument("--input, --window and --radii are required");
    const auto w = tools::parseList(window_s, "--window");
    if (w.size() != 4 && w.size() != 6) throw std::invalid_argument("--window needs 4 (2D) or 6 (3D) numbers");
    const bool three = w.size() == 6;
    const auto radii = tools::parseList(radii_s, "--radii");
    const quality::EdgeCorrection mode = quality::edgeCorrectionFromString(mode_s);
    std::ifstream in(input);
    if (!in) throw std::invalid_argument("cannot open '" + input + "'");
    std::vector<Eigen::Vector2d> p2;
    std::vector<Eigen::Vector3d> p3;
    std::string line;
    size_t lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      for (char& c : line)
        if (c == ';' || c == '\t' || c == ' ') c = ',';
      std::vector<double> v;
      std::stringstream ss(line);
      std::string item;
      bool bad = false;
      while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        char* end = nullptr;
        const double x = std::strtod(item.c_str(), &end);
        if (end == item.c_str() || *end != '\0') bad = true;
        v.push_back(x);
      }
      if (v.empty() && !bad) continue;
      if (bad) {
        if (p2.empty() && p3.empty() && lineno == 1) continue;  // header
        throw std::invalid_argument(input + ":" + std::to_string(lineno) + ": not numbers: '" + line + "'");
      }
      if (v.size() != (three ? 3u : 2u))
        throw std::invalid_argument(input + ":" + std::to_string(lineno) + ": expected " + (three ? "3" : "2") +
                                    " columns, got " + std::to_string(v.size()));
      if (three) p3.emplace_back(v[0], v[1], v[2]);
      else p2.emplace_back(v[0], v[1]);
    }
    quality::RipleyCurve c;
    if (three) {
      quality::Window3 win;
      win.lo = Eigen::Vector3d(w[0], w[2], w[4]);
      win.hi = Eigen::Vector3d(w[1], w[3], w[5]);
      c = quality::ripleyK3D(p3, win, radii, mode, area);
    } else {
      c = quality::ripleyK2D(p2, quality::Window2{w[0], w[1], w[2], w[3]}, radii, mode, area);
    }
    std::cout << "{\"radii\": " << tools::jsonList(c.radii) << ", \"K\": " << tools::jsonList(c.K)
              << ", \"L\": " << tools::jsonList(c.L) << "}" << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "robobim ripley: " << e.what() << "\n";
    return 1;
  }
}
