// finger_model_samples: distance/count samples of the 16 finger sensors drawn from the sensor
// model of issue 6 (sensor_model.h), in the samples format of `proxfusion finger-calibrate`.
// Stands in for readings at known distances until the simulator (or a real board) provides them.
//
//   finger_model_samples --out FILE [--seed 1] [--reflectivity 1] [--max-distance 0.06]
//                        [--step 0.0025] [--repeats 5] [--base 10]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "proxfusion/finger_sensing/sensor_model.h"

namespace fs = proxfusion::finger_sensing;

int main(int argc, char** argv) {
  std::string out_path;
  uint64_t seed = 1;
  double reflectivity = 1.0, max_distance = 0.06, step = 0.0025;
  int repeats = 5, base = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "finger_model_samples: " << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--out")
      out_path = value();
    else if (arg == "--seed")
      seed = std::stoull(value());
    else if (arg == "--reflectivity")
      reflectivity = std::stod(value());
    else if (arg == "--max-distance")
      max_distance = std::stod(value());
    else if (arg == "--step")
      step = std::stod(value());
    else if (arg == "--repeats")
      repeats = std::stoi(value());
    else if (arg == "--base")
      base = std::stoi(value());
    else {
      std::cerr << "usage: finger_model_samples --out FILE [--seed N] [--reflectivity R] [--max-distance M]\n"
                   "                            [--step M] [--repeats K] [--base N]\n";
      return 2;
    }
  }
  if (out_path.empty() || step <= 0.0 || max_distance < 0.0 || repeats < 1 || base < 0 || reflectivity <= 0.0) {
    std::cerr << "finger_model_samples: needs --out, step > 0, repeats >= 1, base >= 0, reflectivity > 0\n";
    return 2;
  }
  const auto models = fs::draw_sensor_models(seed);
  std::mt19937_64 rng(seed * 7919 + 17);
  std::ofstream out(out_path);
  out << "# Samples of the finger sensor model of issue 6 (y = r a b^x + c + noise), drawn by\n"
      << "# finger_model_samples --seed " << seed << " --reflectivity " << reflectivity << " --max-distance "
      << max_distance << " --step " << step << " --repeats " << repeats << " --base " << base << "\n";
  for (int i = 0; i < fs::kSensors; ++i) {
    char line[160];
    std::snprintf(line, sizeof(line), "# truth sensor %2d: a = %.2f, b = %.5f, c = %.2f\n", i, models[i].a, models[i].b,
                  models[i].c);
    out << line;
  }
  out << "sensor,distance_m,count\n";
  for (int i = 0; i < fs::kSensors; ++i) {
    for (int k = 0; k < base; ++k) out << i << ",base," << fs::draw_count(models[i], std::nullopt, rng) << "\n";
    for (double x = 0.0; x <= max_distance + 1e-12; x += step) {
      const fs::SurfaceView view{fs::to_centimetres(x), reflectivity, 1.0};
      for (int k = 0; k < repeats; ++k) {
        char distance[32];
        std::snprintf(distance, sizeof(distance), "%.4f", x);
        out << i << "," << distance << "," << fs::draw_count(models[i], view, rng) << "\n";
      }
    }
  }
  if (!out) {
    std::cerr << "finger_model_samples: cannot write " << out_path << "\n";
    return 1;
  }
  return 0;
}
