#include "dem/app/train_loading.hpp"

#include "dem/app/track.hpp"

#include <algorithm>

namespace dem {

double TrainLoading::delay_max() const {
  double most = 0.0;
  for (double d : delay) most = std::max(most, d);
  return most;
}

TrainLoading make_train_loading(const io::RunOptions& o, const std::vector<Wall>& walls) {
  TrainLoading t;
  t.load = o.train.load;
  t.loaded.assign(walls.size(), 0);
  t.delay.assign(walls.size(), 0.0);
  if (!o.train.enable) return t;
  const bool track = o.track.enabled();
  // The load travels in +x at the train's speed: sleeper k sees it (x_k - x_0) / v later.
  const double x0 = track ? track_profile(o).sleeper_centre(0).x() : 0.0;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const Wall& w = walls[k];
    if (track ? is_track_sleeper(w) : w.name == "sleeper") {
      t.loaded[k] = 1;
      if (track) t.delay[k] = (w.x.x() - x0) / o.train.load.speed;
    }
  }
  return t;
}

}  // namespace dem
