#pragma once

#include <filesystem>
#include <string>

#include "assemble/contact/contact_planner.h"

namespace assemble::contact {

/// The cell's tools from a tool file (format `assemble-tools/1`, docs/formats.md):
///
///     {"format": "assemble-tools/1",
///      "tools": [{"kind": "gripper", "max_opening": 0.08, ...},
///                {"kind": "suction", "cup_radius": 0.015, ...}],
///      "density": 2700, "acceleration": 4.9, "tool_change_cost": 0.5}
///
/// At least one tool: at most one gripper, any number of suction cups (a cup changer's; each step
/// uses one). A gripper names its `max_opening` and a
/// suction cup its `cup_radius` (the size a real tool has); their other fields are optional (the
/// gripper's as in ParseGripperJson, the cup's as SuctionParams's members). The result is `base`
/// with use_gripper, gripper, suction and the cell's fields replaced: a kind not listed is not in
/// the cell. Throws InputError "`source`: …" naming the field on malformed JSON, an unknown field
/// or kind, a missing size, a wrong type, a negative or zero size, or no tools.
ContactOptions ParseToolsJson(const std::string& text, const std::string& source,
                              ContactOptions base = {});
/// ParseToolsJson on a file's contents; InputError when it cannot be read.
ContactOptions LoadToolsFile(const std::filesystem::path& path, ContactOptions base = {});

}  // namespace assemble::contact
