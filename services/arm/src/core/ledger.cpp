#include "iwm/arm/ledger.hpp"

namespace iwm::arm {

RequestLedger::Action RequestLedger::admit(const std::string& id, bool cancel) {
  if (cancel) return pending_.count(id) > 0 ? Action::Cancel : Action::CancelUnknown;
  if (done_.count(id) > 0) return Action::Republish;
  if (pending_.count(id) > 0) return Action::InProgress;
  pending_.insert(id);
  return Action::Execute;
}

void RequestLedger::finish(const SampleResult& result) {
  pending_.erase(result.request_id);
  done_[result.request_id] = result;
}

const SampleResult* RequestLedger::stored(const std::string& id) const {
  const auto it = done_.find(id);
  return it == done_.end() ? nullptr : &it->second;
}

}  // namespace iwm::arm
