#pragma once

#include <nlohmann/json.hpp>

#include "assemble/contact/contact_planner.h"
#include "assemble/io/json_util.h"

namespace assemble::cli {

/// A contact in the plan format's shape (docs/formats.md): part-frame points and normals; a grasp
/// with its ε, width and gripper pose, a suction hold with its point, normal, utilisation and cup
/// pose, a push with its force and residual, none with its reason.
inline nlohmann::json ContactToJson(const contact::ContactResult& c) {
  nlohmann::json j = {{"kind", contact::ToString(c.status)}};
  if (c.status == contact::ContactStatus::kGrasp) {
    j["points"] = {io::internal::ToJson(c.points_P[0]), io::internal::ToJson(c.points_P[1])};
    j["normals"] = {io::internal::ToJson(c.normals_P[0]), io::internal::ToJson(c.normals_P[1])};
    j["quality"] = c.quality;
    j["width"] = c.width;
    j["gripper_pose"] = io::internal::PoseToJson(c.X_PG);
    if (c.press) {
      j["press"] = {{"segment", c.press->segment},
                    {"release_pose", io::internal::PoseToJson(c.press->X_WP_release)},
                    {"length", c.press->length},
                    {"point", io::internal::ToJson(c.press->point_P)},
                    {"normal", io::internal::ToJson(c.press->normal_P)},
                    {"force", io::internal::ToJson(c.press->force_P)}};
    }
  } else if (c.status == contact::ContactStatus::kSuction) {
    j["point"] = io::internal::ToJson(c.points_P[0]);
    j["normal"] = io::internal::ToJson(c.normals_P[0]);
    j["quality"] = c.quality;
    j["utilisation"] = c.utilisation;
    j["cup"] = c.cup;
    j["cup_pose"] = io::internal::PoseToJson(c.X_PC);
  } else if (c.status == contact::ContactStatus::kPush) {
    j["point"] = io::internal::ToJson(c.points_P[0]);
    j["normal"] = io::internal::ToJson(c.normals_P[0]);
    j["force"] = io::internal::ToJson(c.force_P);
    j["residual"] = c.quality;
  } else {
    j["reason"] = c.reason;
  }
  return j;
}

}  // namespace assemble::cli
