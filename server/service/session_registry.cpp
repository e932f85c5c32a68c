#include "service/session_registry.hpp"

#include <chrono>

namespace rmgs::service {

std::shared_ptr<Session> SessionRegistry::create(const std::string& name,
                                                 const std::string& session_id,
                                                 const std::string& map_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  int running = 0;
  for (const auto& [id, s] : sessions_)
    if (!s->finished) ++running;
  if (running >= max_active_ || sessions_.count(session_id)) return nullptr;
  auto s = std::make_shared<Session>();
  s->id = session_id;
  s->map_id = map_id;
  s->name = name;
  s->created_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  sessions_[s->id] = s;
  return s;
}

void SessionRegistry::remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  claimed_maps_.erase(it->second->map_id);
  sessions_.erase(it);
}

std::shared_ptr<Session> SessionRegistry::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Session>> SessionRegistry::all() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [id, s] : sessions_)
    out.push_back(s);
  return out;
}

int SessionRegistry::active() const {
  std::lock_guard<std::mutex> lock(mutex_);
  int n = 0;
  for (const auto& [id, s] : sessions_)
    if (!s->finished) ++n;
  return n;
}

void SessionRegistry::mark_finished(Session& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  s.finished = true;
  claimed_maps_.erase(s.map_id);
}

bool SessionRegistry::claim_map(const std::string& map_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  return claimed_maps_.insert(map_id).second;
}

void SessionRegistry::release_map(const std::string& map_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  claimed_maps_.erase(map_id);
}

}  // namespace rmgs::service
