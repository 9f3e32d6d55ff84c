// The day-to-day changes of the simulated lot that are drawn once for all
// days: which container sites stand, and the car in every bay.
#include <numbers>

#include "sim/lot_days.hpp"

namespace roctomap::sim::lot {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

}  // namespace

std::vector<std::vector<bool>> site_presence(size_t sites, int days, nn::Rng& rng) {
  std::vector<std::vector<bool>> present(days, std::vector<bool>(sites, false));
  for (int d = 0; d < days; ++d)
    for (size_t s = 0; s < sites; ++s) {
      const bool before = d > 0 && present[d - 1][s];
      present[d][s] = d == 0 ? rng.uniform() < 0.5f : (before ? rng.uniform() < 0.85f : rng.uniform() < 0.2f);
    }
  return present;
}

std::vector<std::vector<BayCar>> parked_car_history(const LotConfig& cfg, const std::vector<Bay>& bays,
                                                    const std::vector<ContainerSite>& sites,
                                                    const std::vector<std::vector<bool>>& present, nn::Rng& rng,
                                                    IdSource& id) {
  const int days = static_cast<int>(present.size());
  std::vector<std::vector<BayCar>> history(days, std::vector<BayCar>(bays.size()));
  for (int d = 0; d < days; ++d) {
    std::vector<bool> blocked(bays.size(), false);
    for (size_t s = 0; s < sites.size(); ++s)
      if (present[d][s])
        for (int b : sites[s].blocked_bays) blocked[b] = true;
    for (size_t b = 0; b < bays.size(); ++b) {
      BayCar& car = history[d][b];
      const BayCar* prev = d > 0 ? &history[d - 1][b] : nullptr;
      const float u = rng.uniform(), v = rng.uniform();
      if (blocked[b]) continue;
      if (prev && prev->instance != 0 && u < cfg.p_keep) {
        car = *prev;
        continue;
      }
      const bool arrive = d == 0 ? v < cfg.p_occupied_first_day : v < cfg.p_arrive;
      if (!arrive) continue;
      const Bay& bay = bays[b];
      car.instance = id();
      car.shape = random_car(rng);
      const float gap = rng.uniform(0.25f, 0.7f);
      const float edge = bay.centre.y() + bay.aisle_side * 0.5f * kBayDepth;
      car.xy = {bay.centre.x() + rng.uniform(-0.12f, 0.12f),
                edge - bay.aisle_side * (gap + 0.5f * car.shape.length)};
      const bool nose_in = rng.uniform() < 0.75f;
      car.yaw = (nose_in ? -bay.aisle_side : bay.aisle_side) * kPi / 2 + rng.uniform(-0.03f, 0.03f);
    }
  }
  return history;
}

}  // namespace roctomap::sim::lot
