// The viewer's Catalog (viewer/catalog.hpp) over the server's sessions and map store: live
// sessions are read from their Pipeline (the optimizer's snapshot, keyframe poses, the
// latest camera pose, the status); a finished session and a stored map are read once from
// the map store (the finished session's map is stored by then).
#pragma once

#include <string>

#include "service/session_registry.hpp"
#include "storage/map_store.hpp"
#include "viewer/catalog.hpp"

namespace rmgs::service {

// PROTOCOL.md's objects, shared with the tests.
nlohmann::json viewer_session_json(const Session& s);
nlohmann::json viewer_map_json(const storage::MapInfo& m);
nlohmann::json viewer_status_json(const PipelineStatus& s);

class ViewerCatalog : public viewer::Catalog {
 public:
  // Both must outlive the catalog and every feed it opened.
  ViewerCatalog(SessionRegistry& sessions, storage::MapStore& store)
      : sessions_(sessions), store_(store) {}

  std::vector<nlohmann::json> sessions() override;
  std::vector<nlohmann::json> maps() override;
  std::optional<nlohmann::json> session(const std::string& id) override;
  std::optional<viewer::Target> default_target() override;
  // Cheap (no map is loaded here; feeds load on their first snapshot).
  std::shared_ptr<viewer::MapFeed> open(const viewer::Target& target) override;

 private:
  SessionRegistry& sessions_;
  storage::MapStore& store_;
};

}  // namespace rmgs::service
