#include "bounded_source.hpp"

namespace rlgc::cli {

bool BoundedSource::read(EventBlock& block) {
  if (!stopping_) {
    const bool interrupted = interrupted_.load();
    if (interrupted || (duration_s_ > 0.0 && card_s_ >= duration_s_)) {
      stopping_ = true;
      why_ = interrupted ? "interrupted (Ctrl-C)" : "duration reached";
      if (!inner_.request_stop()) return false;
    }
  }
  if (!inner_.read(block)) {
    if (why_.empty()) why_ = "source ended";
    return false;
  }
  card_s_ = info().clock.seconds(block.complete_until_tick);
  return true;
}

}  // namespace rlgc::cli
