// The movers' motion: where a mover is at a time of its day, and the
// primitives of every mover present then.
#include <algorithm>
#include <numbers>

#include "sim/labels.hpp"
#include "sim/parking_lot.hpp"

namespace roctomap::sim {

MoverState mover_state(const Mover& m, double t) {
  MoverState st;
  double tau = t - m.start;
  if (tau < 0.0 || m.speed <= 0.0) return st;
  const double len = m.path.length();
  const double stop = m.pause_at >= 0.0 ? std::min(m.pause_at, len) : len;
  auto place = [&](double s, bool moving) {
    st.present = true;
    st.moving = moving;
    st.s = s;
    st.xy = m.path.at(s, &st.heading);
    return st;
  };
  if (tau < m.wait_before) return place(0.0, false);
  tau -= m.wait_before;
  if (tau < stop / m.speed) return place(tau * m.speed, true);
  tau -= stop / m.speed;
  if (m.pause_at >= 0.0) {
    if (tau < m.pause) return place(stop, false);
    tau -= m.pause;
    if (tau < (len - stop) / m.speed) return place(stop + tau * m.speed, true);
    tau -= (len - stop) / m.speed;
  }
  if (tau < m.wait_after) return place(len, false);
  return st;
}

void movers_at(const Day& day, double t, std::vector<Primitive>& out) {
  for (const Mover& m : day.movers) {
    const MoverState st = mover_state(m, t);
    if (!st.present) continue;
    const Eigen::Vector2f xy = st.xy.cast<float>();
    const float yaw = static_cast<float>(st.heading);
    switch (m.kind) {
      case MoverKind::kCar:
        add_car(out, m.car, xy, yaw, st.moving ? sk::kMovingCar : sk::kCar, m.instance);
        break;
      case MoverKind::kPedestrian:
        add_person(out, m.person, xy, yaw, st.moving ? static_cast<float>(st.s / 0.75 * std::numbers::pi) : 0.0f,
                   st.moving ? sk::kMovingPerson : sk::kPerson, m.instance);
        break;
      case MoverKind::kCyclist:
        add_cyclist(out, m.person, xy, yaw, static_cast<float>(st.s / 2.1 * 2.0 * std::numbers::pi),
                    st.moving ? sk::kMovingBicyclist : sk::kBicyclist, m.instance);
        break;
    }
  }
}

}  // namespace roctomap::sim
