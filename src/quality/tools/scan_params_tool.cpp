// robobim scan-params: optimal scan parameters for a wall distance, one
// setting's predicted density and uniformity, or the Fig. 3.7 maps.
#include "robobim/common/robot_model.h"
#include "robobim/quality/config.h"
#include "robobim/quality/image.h"
#include "robobim/quality/scan_model.h"
#include "tool_util.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>

using namespace robobim;
using namespace robobim::quality;

namespace {

constexpr double kDeg = M_PI / 180;

void usage(std::ostream& os) {
  os << "Usage: robobim scan-params --distance D [options]          optimise (v, gimbal rate, sweep)\n"
        "       robobim scan-params --evaluate --distance D --speed V --rate-deg R [--sweep-deg A,B] [--hold-deg H]\n"
        "                           [--points-out FILE.csv]            predict one setting\n"
        "       robobim scan-params --sweep --out DIR [--distances D1,D2,...]   Fig. 3.7 maps\n\n"
        "Models a pass along a wall (exact ray-plane hits of every firing of the LiDAR\n"
        "model, gimbal triangle sweep, robot speed) and scores the wall points with\n"
        "Ripley's L (1 = complete spatial randomness or regular, lower = clustered).\n\n"
        "Options:\n"
        "  --config FILE            config/quality.yaml (sections scan_model, optimizer, sweep)\n"
        "  --lidar FILE             config/sensors/vlp32c.yaml\n"
        "  --urdf FILE --robot FILE robot description (urdf/robobim.urdf, config/robot.yaml)\n"
        "  --min-density X          [points/m^2] optimiser constraint (config: optimizer.min_density)\n"
        "  --max-time-per-metre T   [s/m] optimiser constraint (config: optimizer.max_time_per_metre)\n"
        "  --sweep-deg A,B          gimbal reversal angles [deg] for --evaluate (default -60,60)\n"
        "Output: JSON on stdout; --sweep writes DIR/uniformity_d<D>.csv/.png per distance,\n"
        "DIR/gimbal_comparison_d<D>.png/.csv (Fig. 3.7b) and DIR/summary.json.\n";
}

std::string fmt(double v, int prec = 3) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

std::string settingJson(const ScanSetting& s, const ScanEvaluation& e, double rpm) {
  std::ostringstream o;
  o.precision(10);
  o << "{\"robot_speed\": " << s.speed << ", \"gimbal_sweep_rate\": " << s.gimbal.rate
    << ", \"gimbal_sweep_min\": " << s.gimbal.min << ", \"gimbal_sweep_max\": " << s.gimbal.max
    << ", \"wall_distance\": " << s.wall_distance << ", \"lidar_rpm\": " << rpm
    << ", \"predicted_density\": " << e.density << ", \"predicted_uniformity\": " << e.uniformity
    << ", \"predicted_coverage\": " << e.coverage << ", \"time_per_metre\": " << e.time_per_metre
    << ", \"gimbal_sweep_rate_deg\": " << s.gimbal.rate / kDeg << ", \"gimbal_sweep_deg\": ["
    << s.gimbal.min / kDeg << ", " << s.gimbal.max / kDeg << "], \"gimbal_held\": " << (s.gimbal.rate == 0 ? "true" : "false")
    << ", \"gimbal_hold_deg\": " << (s.gimbal.rate == 0 ? s.gimbal.hold / kDeg : 0.0) << "}";
  return o.str();
}

// Heat map of uniformity over (speed, rate) with a shared colour scale.
bool drawMap(const SweepMap& m, double lo, double hi, double min_density, const std::string& path,
             std::string* err) {
  const int W = 760, H = 600, left = 100, right = 130, top = 60, bottom = 80;
  Image img(W, H);
  const Rgb black{0, 0, 0}, grey{120, 120, 120};
  const int pw = W - left - right, ph = H - top - bottom;
  const size_t ns = m.speeds.size(), nr = m.rates.size();
  size_t best_r = 0, best_s = 0;
  double best = -1;
  for (size_t r = 0; r < nr; ++r)
    for (size_t s = 0; s < ns; ++s) {
      const ScanEvaluation& e = m.at(r, s);
      const int x0 = left + static_cast<int>(pw * s / ns), x1 = left + static_cast<int>(pw * (s + 1) / ns);
      const int y1 = top + ph - static_cast<int>(ph * r / nr), y0 = top + ph - static_cast<int>(ph * (r + 1) / nr);
      img.fillRect(x0, y0, x1, y1, viridis(hi > lo ? (e.uniformity - lo) / (hi - lo) : 0.5));
      if (e.density < min_density)  // below the density constraint: hatched
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            if ((x + y) % 8 == 0) img.set(x, y, grey);
      if (e.density >= min_density && e.uniformity > best) best = e.uniformity, best_r = r, best_s = s;
    }
  if (best >= 0) {  // best feasible cell
    const int x0 = left + static_cast<int>(pw * best_s / ns), x1 = left + static_cast<int>(pw * (best_s + 1) / ns);
    const int y1 = top + ph - static_cast<int>(ph * best_r / nr), y0 = top + ph - static_cast<int>(ph * (best_r + 1) / nr);
    for (int k = 0; k < 3; ++k) {
      img.line(x0 + k, y0 + k, x1 - 1 - k, y0 + k, Rgb{255, 255, 255});
      img.line(x0 + k, y1 - 1 - k, x1 - 1 - k, y1 - 1 - k, Rgb{255, 255, 255});
      img.line(x0 + k, y0 + k, x0 + k, y1 - 1 - k, Rgb{255, 255, 255});
      img.line(x1 - 1 - k, y0 + k, x1 - 1 - k, y1 - 1 - k, Rgb{255, 255, 255});
    }
  }
  img.line(left, top + ph, left + pw, top + ph, black);
  img.line(left, top, left, top + ph, black);
  for (size_t s = 0; s < ns; s += std::max<size_t>(1, ns / 6)) {
    const int x = left + static_cast<int>(pw * (s + 0.5) / ns);
    img.line(x, top + ph, x, top + ph + 6, black);
    const std::string t = fmt(m.speeds[s], 2);
    img.text(x - Image::textWidth(t) / 2, top + ph + 12, t, black);
  }
  for (size_t r = 0; r < nr; r += std::max<size_t>(1, nr / 6)) {
    const int y = top + ph - static_cast<int>(ph * (r + 0.5) / nr);
    img.line(left - 6, y, left, y, black);
    const std::string t = fmt(m.rates[r] / kDeg, 0);
    img.text(left - 10 - Image::textWidth(t), y - 7, t, black);
  }
  img.text(left + pw / 2 - Image::textWidth("ROBOT SPEED [M/S]") / 2, H - 36, "robot speed [m/s]", black);
  img.text(8, top - 30, "gimbal rate [deg/s]", black);
  const std::string title = "d = " + fmt(m.wall_distance, 1) + " m, sweep " + fmt(m.sweep_min / kDeg, 0) + ".." +
                            fmt(m.sweep_max / kDeg, 0) + " deg: uniformity";
  img.text(left, 12, title, black);
  // Colour bar.
  const int cb = left + pw + 30;
  for (int y = 0; y < ph; ++y) img.fillRect(cb, top + y, cb + 24, top + y + 1, viridis(1.0 - double(y) / ph));
  img.text(cb - 4, top - 20, fmt(hi, 2), black);
  img.text(cb - 4, top + ph + 6, fmt(lo, 2), black);
  return img.writePng(path, err);
}

// Scatter of wall points (x along, z up) for Fig. 3.7b.
void drawPoints(Image* img, int x0, int y0, int w, int h, const WallScan& s, const std::string& title) {
  const Rgb black{0, 0, 0};
  img->fillRect(x0, y0, x0 + w, y0 + h, Rgb{250, 250, 250});
  for (const auto& p : s.sample) {
    const int x = x0 + static_cast<int>(p.x() / s.window.width() * (w - 1));
    const int y = y0 + h - 1 - static_cast<int>(p.y() / s.window.height() * (h - 1));
    img->set(x, y, Rgb{20, 60, 160});
  }
  img->line(x0, y0, x0 + w, y0, black);
  img->line(x0, y0 + h, x0 + w, y0 + h, black);
  img->line(x0, y0, x0, y0 + h, black);
  img->line(x0 + w, y0, x0 + w, y0 + h, black);
  img->text(x0, y0 - 22, title, black);
}

bool makeDir(const std::string& d) {
  struct stat st;
  if (stat(d.c_str(), &st) == 0) return S_ISDIR(st.st_mode);
  std::string cur;
  std::stringstream ss(d);
  std::string part;
  if (!d.empty() && d[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    mkdir(cur.c_str(), 0755);
  }
  return stat(d.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string src = tools::sourceDir();
  std::string config = src + "/config/quality.yaml", lidar_path = src + "/config/sensors/vlp32c.yaml";
  std::string urdf = src + "/urdf/robobim.urdf", robot_yaml = src + "/config/robot.yaml";
  std::string out_dir, points_out;
  bool sweep = false, evaluate = false;
  double distance = -1, speed = -1, rate_deg = 0, hold_deg = 0, min_density = -1, max_tpm = -1;
  std::vector<double> sweep_deg = {-60, 60}, distances;
  try {
    for (cli::Args args(argc, argv); args.next();) {
      if (args.help()) {
        usage(std::cout);
        return 0;
      } else if (args.is("--config")) config = args.value();
      else if (args.is("--lidar")) lidar_path = args.value();
      else if (args.is("--urdf")) urdf = args.value();
      else if (args.is("--robot")) robot_yaml = args.value();
      else if (args.is("--sweep")) sweep = true;
      else if (args.is("--evaluate")) evaluate = true;
      else if (args.is("--out")) out_dir = args.value();
      else if (args.is("--points-out")) points_out = args.value();
      else if (args.is("--distance")) distance = args.number();
      else if (args.is("--distances")) distances = args.list();
      else if (args.is("--speed")) speed = args.number();
      else if (args.is("--rate-deg")) rate_deg = args.number();
      else if (args.is("--hold-deg")) hold_deg = args.number();
      else if (args.is("--sweep-deg")) sweep_deg = args.list();
      else if (args.is("--min-density")) min_density = args.number();
      else if (args.is("--max-time-per-metre")) max_tpm = args.number();
      else args.unknown(" (--help lists them)");
    }
    if (sweep_deg.size() != 2 || !(sweep_deg[1] > sweep_deg[0]))
      throw std::invalid_argument("--sweep-deg needs MIN,MAX with MAX > MIN");
    QualityConfig cfg = loadQualityConfig(config);
    if (min_density >= 0) cfg.optimizer.min_density = min_density;
    if (max_tpm > 0) cfg.optimizer.max_time_per_metre = max_tpm;
    if (!distances.empty()) cfg.sweep.distances = distances;
    const LidarModel lidar = LidarModel::load(lidar_path);
    const RobotModel robot = RobotModel::load(urdf, robot_yaml);
    cfg.optimizer.speed_max = std::min(cfg.optimizer.speed_max, robot.chassis().max_speed);
    cfg.optimizer.rate_max = std::min(cfg.optimizer.rate_max, robot.gimbal().max_velocity);
    const ScanModel model(lidar, robot, cfg.scan_model);

    if (evaluate) {
      if (!(distance > 0) || !(speed > 0)) throw std::invalid_argument("--evaluate needs --distance > 0 and --speed > 0");
      ScanSetting s;
      s.speed = speed;
      s.wall_distance = distance;
      s.gimbal.rate = rate_deg * kDeg;
      s.gimbal.min = sweep_deg[0] * kDeg;
      s.gimbal.max = sweep_deg[1] * kDeg;
      s.gimbal.hold = hold_deg * kDeg;
      const ScanEvaluation e = model.evaluate(s);
      if (!points_out.empty()) {
        const WallScan w = model.scanWall(s, 0.0);
        std::ofstream f(points_out);
        if (!f) throw std::invalid_argument("cannot write '" + points_out + "'");
        f << "x,z\n";
        f.precision(9);
        for (const auto& p : w.sample) f << p.x() << "," << p.y() << "\n";
      }
      std::cout << settingJson(s, e, lidar.rpm) << std::endl;
      return 0;
    }

    if (sweep) {
      if (out_dir.empty()) throw std::invalid_argument("--sweep needs --out DIR");
      if (!makeDir(out_dir)) throw std::invalid_argument("cannot create '" + out_dir + "'");
      std::vector<SweepMap> maps;
      for (double d : cfg.sweep.distances) {
        std::cerr << "scan-params: map for d = " << d << " m (" << cfg.sweep.speeds.size() * cfg.sweep.rates.size()
                  << " settings)\n";
        maps.push_back(sweepMap(model, d, cfg.sweep.speeds, cfg.sweep.rates, cfg.sweep.sweep_min, cfg.sweep.sweep_max));
      }
      double lo = 1, hi = 0;
      for (const auto& m : maps)
        for (const auto& c : m.cells) lo = std::min(lo, c.uniformity), hi = std::max(hi, c.uniformity);
      std::ostringstream summary;
      summary << "{\"maps\": [";
      for (size_t k = 0; k < maps.size(); ++k) {
        const SweepMap& m = maps[k];
        const std::string base = out_dir + "/uniformity_d" + fmt(m.wall_distance, 1);
        std::ofstream csv(base + ".csv");
        csv << "wall_distance_m,speed_mps,gimbal_rate_degps,uniformity,density_ppm2,coverage,time_per_metre_s\n";
        size_t br = 0, bs = 0;
        double best = -1;
        for (size_t r = 0; r < m.rates.size(); ++r)
          for (size_t s = 0; s < m.speeds.size(); ++s) {
            const ScanEvaluation& e = m.at(r, s);
            csv << m.wall_distance << "," << m.speeds[s] << "," << m.rates[r] / kDeg << "," << e.uniformity << ","
                << e.density << "," << e.coverage << "," << e.time_per_metre << "\n";
            if (e.density >= cfg.optimizer.min_density && e.uniformity > best) best = e.uniformity, br = r, bs = s;
          }
        std::string err;
        if (!drawMap(m, lo, hi, cfg.optimizer.min_density, base + ".png", &err)) throw std::runtime_error(err);
        summary << (k ? ", " : "") << "{\"wall_distance\": " << m.wall_distance << ", \"csv\": \"" << base
                << ".csv\", \"png\": \"" << base << ".png\", \"best_uniformity\": " << best
                << ", \"best_speed\": " << m.speeds[bs] << ", \"best_rate_deg\": " << m.rates[br] / kDeg << "}";
      }
      summary << "]";
      // Fig. 3.7b: with and without the gimbal at the comparison distance.
      const double d = cfg.sweep.comparison_distance;
      std::cerr << "scan-params: optimising at d = " << d << " m for the gimbal comparison\n";
      const OptimizerResult opt = optimizeScanParameters(model, d, cfg.optimizer);
      ScanSetting fixed = opt.setting;
      fixed.gimbal.rate = 0;
      fixed.gimbal.hold = 0;
      fixed.gimbal.min = fixed.gimbal.max = 0;  // held level
      const ScanEvaluation e_fixed = model.evaluate(fixed);
      const WallScan w_fixed = model.scanWall(fixed, 0), w_opt = model.scanWall(opt.setting, 0);
      // Both patches at true aspect ratio (x along the wall, z up), side by side.
      const int ph = 520;
      const int pw = std::max(60, static_cast<int>(ph * cfg.scan_model.patch_length / cfg.scan_model.wall_height));
      const int gap = std::max(40, 460 - pw);
      Image img(std::max(1000, 2 * pw + gap + 80), ph + 110);
      drawPoints(&img, 40, 80, pw, ph, w_fixed,
                 "gimbal held level: U " + fmt(e_fixed.uniformity, 3) + ", " + fmt(e_fixed.density / 1000, 0) + "k/m2");
      drawPoints(&img, 40 + pw + gap, 80, pw, ph, w_opt,
                 (opt.setting.gimbal.rate == 0 ? "optimum, gimbal held " + fmt(opt.setting.gimbal.hold / kDeg, 0) + " deg"
                                               : "optimum, gimbal " + fmt(opt.setting.gimbal.rate / kDeg, 0) + " deg/s") +
                     ": U " + fmt(opt.evaluation.uniformity, 3) +
                     ", " + fmt(opt.evaluation.density / 1000, 0) + "k/m2");
      img.text(40, 12, "d = " + fmt(d, 1) + " m, v = " + fmt(opt.setting.speed, 2) + " m/s: " +
                           fmt(cfg.scan_model.patch_length, 1) + " x " + fmt(cfg.scan_model.wall_height, 1) +
                           " m of wall, random sample of the hits", Rgb{0, 0, 0});
      const std::string cbase = out_dir + "/gimbal_comparison_d" + fmt(d, 1);
      std::string err;
      if (!img.writePng(cbase + ".png", &err)) throw std::runtime_error(err);
      std::ofstream ccsv(cbase + ".csv");
      ccsv << "t_m,l_minus_t_no_gimbal_m,l_minus_t_gimbal_m\n";
      for (size_t i = 0; i < e_fixed.radii.size(); ++i)
        ccsv << e_fixed.radii[i] << "," << e_fixed.l_minus_t[i] << ","
             << (i < opt.evaluation.l_minus_t.size() ? opt.evaluation.l_minus_t[i] : NAN) << "\n";
      summary << ", \"comparison\": {\"wall_distance\": " << d << ", \"png\": \"" << cbase << ".png\", \"no_gimbal\": "
              << settingJson(fixed, e_fixed, lidar.rpm) << ", \"optimal\": " << settingJson(opt.setting, opt.evaluation, lidar.rpm)
              << ", \"feasible\": " << (opt.feasible ? "true" : "false") << "}}";
      std::ofstream(out_dir + "/summary.json") << summary.str() << "\n";
      std::cout << summary.str() << std::endl;
      return 0;
    }

    if (!(distance > 0)) throw std::invalid_argument("--distance D (> 0) is required (or --sweep / --evaluate)");
    const OptimizerResult r = optimizeScanParameters(model, distance, cfg.optimizer);
    std::cout << "{\"feasible\": " << (r.feasible ? "true" : "false") << ", \"message\": \"" << r.message
              << "\", \"evaluations\": " << r.evaluations << ", \"min_density\": " << cfg.optimizer.min_density
              << ", \"max_time_per_metre\": " << cfg.optimizer.max_time_per_metre
              << ", \"parameters\": " << settingJson(r.setting, r.evaluation, lidar.rpm) << "}" << std::endl;
    return r.feasible ? 0 : 3;
  } catch (const std::exception& e) {
    std::cerr << "robobim scan-params: " << e.what() << "\n";
    return 1;
  }
}
