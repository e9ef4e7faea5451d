#include "assemble/contact/gripper.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assemble/common/error.h"

namespace assemble::contact {

namespace {

using nlohmann::json;

// One length: the user's value or the default fraction of the reference length.
double LengthOr(const std::optional<double>& value, double fraction, double reference_length) {
  return value ? *value : fraction * reference_length;
}

void RequirePositive(double value, const char* name) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw InputError(fmt::format("gripper: {} must be a positive length, got {}", name, value));
  }
}

}  // namespace

Gripper ResolveGripper(const GripperParams& params, double reference_length) {
  ASSEMBLE_THROW_UNLESS(reference_length > 0 && std::isfinite(reference_length),
                        "gripper reference length must be positive, got {}", reference_length);
  const double d = reference_length;
  Gripper g;
  g.max_opening = LengthOr(params.max_opening, kDefaultMaxOpening, d);
  g.min_opening = LengthOr(params.min_opening, kDefaultMinOpening, d);
  g.pad_width = LengthOr(params.pad_width, kDefaultPadWidth, d);
  g.pad_height = LengthOr(params.pad_height, kDefaultPadHeight, d);
  g.finger_thickness = LengthOr(params.finger_thickness, kDefaultFingerThickness, d);
  g.finger_length = LengthOr(params.finger_length, kDefaultFingerLength, d);
  g.palm_thickness = LengthOr(params.palm_thickness, kDefaultPalmThickness, d);
  g.standoff = LengthOr(params.standoff, kDefaultStandoff, d);
  g.contact_patch_radius =
      params.contact_patch_radius ? *params.contact_patch_radius : g.pad_width / 4;
  g.pusher_radius = LengthOr(params.pusher_radius, kDefaultPusherRadius, d);
  g.pusher_length = LengthOr(params.pusher_length, kDefaultPusherLength, d);
  g.approach_directions = params.approach_directions;
  g.prefer_from_above = params.prefer_from_above;
  g.mu = params.mu;
  g.cone_edges = params.cone_edges;

  RequirePositive(g.max_opening, "max_opening");
  RequirePositive(g.pad_width, "pad_width");
  RequirePositive(g.pad_height, "pad_height");
  RequirePositive(g.finger_thickness, "finger_thickness");
  RequirePositive(g.finger_length, "finger_length");
  RequirePositive(g.palm_thickness, "palm_thickness");
  RequirePositive(g.standoff, "standoff");
  RequirePositive(g.contact_patch_radius, "contact_patch_radius");
  RequirePositive(g.pusher_radius, "pusher_radius");
  RequirePositive(g.pusher_length, "pusher_length");
  if (!(g.min_opening >= 0) || !(g.min_opening < g.max_opening)) {
    throw InputError(fmt::format("gripper: min_opening {} must be >= 0 and below max_opening {}",
                                 g.min_opening, g.max_opening));
  }
  if (!(g.finger_length > g.pad_height)) {
    throw InputError(fmt::format("gripper: finger_length {} must exceed pad_height {}",
                                 g.finger_length, g.pad_height));
  }
  if (!(g.mu >= 0) || !std::isfinite(g.mu)) {
    throw InputError(fmt::format("gripper: mu must be a finite number >= 0, got {}", g.mu));
  }
  if (g.cone_edges < 3 || g.cone_edges > 64) {
    throw InputError(fmt::format("gripper: cone_edges must be in [3, 64], got {}", g.cone_edges));
  }
  if (g.approach_directions < 1 || g.approach_directions > 64) {
    throw InputError(fmt::format("gripper: approach_directions must be in [1, 64], got {}",
                                 g.approach_directions));
  }
  return g;
}

GripperParams ParseGripperJson(const std::string& text, const std::string& source,
                               GripperParams base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(fmt::format("{}: not valid JSON ({})", source, e.what()));
  }
  if (!j.is_object())
    throw InputError(fmt::format("{}: expected a JSON object of gripper fields", source));
  GripperParams p = base;
  auto number = [&](const std::string& key, const json& value) {
    if (!value.is_number() || !std::isfinite(value.get<double>())) {
      throw InputError(
          fmt::format("{}: field '{}': expected a number, got {}", source, key, value.dump()));
    }
    return value.get<double>();
  };
  auto length = [&](const std::string& key, const json& value) {
    const double v = number(key, value);
    if (v < 0 || (v == 0 && key != "min_opening")) {
      throw InputError(
          fmt::format("{}: field '{}': expected a positive length, got {}", source, key, v));
    }
    return v;
  };
  auto integer = [&](const std::string& key, const json& value) {
    if (!value.is_number_integer()) {
      throw InputError(
          fmt::format("{}: field '{}': expected an integer, got {}", source, key, value.dump()));
    }
    return value.get<int>();
  };
  for (const auto& [key, value] : j.items()) {
    if (key == "max_opening")
      p.max_opening = length(key, value);
    else if (key == "min_opening")
      p.min_opening = length(key, value);
    else if (key == "pad_width")
      p.pad_width = length(key, value);
    else if (key == "pad_height")
      p.pad_height = length(key, value);
    else if (key == "finger_thickness")
      p.finger_thickness = length(key, value);
    else if (key == "finger_length")
      p.finger_length = length(key, value);
    else if (key == "palm_thickness")
      p.palm_thickness = length(key, value);
    else if (key == "standoff")
      p.standoff = length(key, value);
    else if (key == "contact_patch_radius")
      p.contact_patch_radius = length(key, value);
    else if (key == "pusher_radius")
      p.pusher_radius = length(key, value);
    else if (key == "pusher_length")
      p.pusher_length = length(key, value);
    else if (key == "approach_directions")
      p.approach_directions = integer(key, value);
    else if (key == "cone_edges")
      p.cone_edges = integer(key, value);
    else if (key == "mu") {
      p.mu = number(key, value);
      if (p.mu < 0)
        throw InputError(
            fmt::format("{}: field 'mu': expected a number >= 0, got {}", source, p.mu));
    } else if (key == "prefer_from_above") {
      if (!value.is_boolean()) {
        throw InputError(fmt::format("{}: field '{}': expected true or false, got {}", source, key,
                                     value.dump()));
      }
      p.prefer_from_above = value.get<bool>();
    } else {
      throw InputError(fmt::format("{}: unknown gripper field '{}'", source, key));
    }
  }
  return p;
}

GripperParams LoadGripperFile(const std::filesystem::path& path, GripperParams base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read the gripper file", path.string()));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseGripperJson(buffer.str(), path.string(), base);
}

}  // namespace assemble::contact
