#pragma once
// What changes from day to day in the simulated parking lot: the container
// sites and the parked cars of every day (parked_cars.cpp, drawn when the lot
// is laid out), and one day's people and movers (day_movers.cpp, drawn when
// the day is asked for).
#include <cstdint>
#include <vector>

#include "sim/lot_layout.hpp"
#include "sim/parking_lot.hpp"

namespace roctomap::sim::lot {

// --- parked_cars.cpp ---
// [day][site]: present on the first day with probability 0.5, then kept with
// 0.85 or put up again with 0.2.
std::vector<std::vector<bool>> site_presence(size_t sites, int days, nn::Rng& rng);
// [day][bay]: a car stays with p_keep, else the bay is free and may be taken
// again (p_arrive; p_occupied_first_day on day 1) by a new car, parked a little
// off the bay's centre, mostly nose in. Bays under a present site stay free.
std::vector<std::vector<BayCar>> parked_car_history(const LotConfig& cfg, const std::vector<Bay>& bays,
                                                    const std::vector<ContainerSite>& sites,
                                                    const std::vector<std::vector<bool>>& present, nn::Rng& rng,
                                                    IdSource& id);

// --- day_movers.cpp ---
// Drawing one day's people and movers into `day` (which holds its parked
// cars and robot path already).
struct DayDraw {
  const LotConfig& cfg;
  const std::vector<Bay>& bays;
  Day& day;
  nn::Rng& rng;    // the day's generator
  IdSource& id;    // the day's instance ids
  uint32_t id_end;  // one past the day's last id: movers beyond it are left out
  double T;         // s, the day's duration
};
// People standing beside parked cars or chatting in pairs on the sidewalks
// (static, into day.statics).
void add_standing_people(DayDraw& d);
// Cars on the road and through the lot, cyclists, and walking people alone or
// in groups (into day.movers).
void add_movers(DayDraw& d);

}  // namespace roctomap::sim::lot
