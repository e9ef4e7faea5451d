#include "assemble/contact/tools.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assemble/common/error.h"

namespace assemble::contact {

namespace {

using nlohmann::json;

double Number(const json& value, const std::string& where) {
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    throw InputError(fmt::format("{}: expected a number, got {}", where, value.dump()));
  }
  return value.get<double>();
}

double Positive(const json& value, const std::string& where) {
  const double v = Number(value, where);
  if (!(v > 0)) throw InputError(fmt::format("{}: expected a positive number, got {}", where, v));
  return v;
}

SuctionParams ParseSuction(const json& tool, const std::string& where) {
  if (!tool.contains("cup_radius")) {
    throw InputError(fmt::format("{}: a suction cup needs its 'cup_radius'", where));
  }
  SuctionParams p;
  for (const auto& [key, value] : tool.items()) {
    const std::string field = fmt::format("{}: field '{}'", where, key);
    if (key == "kind") continue;
    if (key == "cup_radius") {
      p.cup_radius = Positive(value, field);
    } else if (key == "cup_height") {
      p.cup_height = Positive(value, field);
    } else if (key == "compliance") {
      p.compliance = Positive(value, field);
    } else if (key == "stem_radius") {
      p.stem_radius = Positive(value, field);
    } else if (key == "stem_length") {
      p.stem_length = Positive(value, field);
    } else if (key == "flange_radius") {
      p.flange_radius = Positive(value, field);
    } else if (key == "flange_thickness") {
      p.flange_thickness = Positive(value, field);
    } else if (key == "vacuum_pressure") {
      p.vacuum_pressure = Positive(value, field);
    } else if (key == "rated_force") {
      p.rated_force = Positive(value, field);
    } else if (key == "mu") {
      p.mu = Number(value, field);
      if (p.mu < 0)
        throw InputError(fmt::format("{}: expected a number >= 0, got {}", field, p.mu));
    } else if (key == "safety_factor") {
      p.safety_factor = Number(value, field);
      if (!(p.safety_factor >= 1)) {
        throw InputError(fmt::format("{}: expected a number >= 1, got {}", field, p.safety_factor));
      }
    } else {
      throw InputError(fmt::format("{}: unknown suction cup field '{}'", where, key));
    }
  }
  return p;
}

}  // namespace

ContactOptions ParseToolsJson(const std::string& text, const std::string& source,
                              ContactOptions base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(fmt::format("{}: not valid JSON ({})", source, e.what()));
  }
  if (!j.is_object()) throw InputError(fmt::format("{}: expected a JSON object", source));
  ContactOptions options = base;
  options.use_gripper = false;
  options.suction.clear();
  bool tools_seen = false;
  for (const auto& [key, value] : j.items()) {
    const std::string field = fmt::format("{}: field '{}'", source, key);
    if (key == "format") {
      if (value != "assemble-tools/1") {
        throw InputError(
            fmt::format("{}: expected \"assemble-tools/1\", got {}", field, value.dump()));
      }
    } else if (key == "density") {
      options.density = Positive(value, field);
    } else if (key == "acceleration") {
      options.acceleration = Number(value, field);
      if (options.acceleration < 0) {
        throw InputError(
            fmt::format("{}: expected a number >= 0, got {}", field, options.acceleration));
      }
    } else if (key == "tool_change_cost") {
      options.tool_change_cost = Number(value, field);
      if (options.tool_change_cost < 0) {
        throw InputError(
            fmt::format("{}: expected a number >= 0, got {}", field, options.tool_change_cost));
      }
    } else if (key == "tools") {
      tools_seen = true;
      if (!value.is_array()) {
        throw InputError(fmt::format("{}: expected a list of tools, got {}", field, value.dump()));
      }
      for (std::size_t k = 0; k < value.size(); ++k) {
        const json& tool = value[k];
        const std::string where = fmt::format("{}: tools[{}]", source, k);
        if (!tool.is_object() || !tool.contains("kind") || !tool["kind"].is_string()) {
          throw InputError(
              fmt::format("{}: expected an object with a \"kind\" (\"gripper\" or "
                          "\"suction\")",
                          where));
        }
        const std::string kind = tool["kind"].get<std::string>();
        if (kind == "gripper") {
          if (options.use_gripper) {
            throw InputError(fmt::format("{}: a second gripper (a cell has at most one)", where));
          }
          if (!tool.contains("max_opening")) {
            throw InputError(fmt::format("{}: a gripper needs its 'max_opening'", where));
          }
          json fields = tool;
          fields.erase("kind");
          options.gripper = ParseGripperJson(fields.dump(), where, base.gripper);
          options.use_gripper = true;
        } else if (kind == "suction") {
          options.suction.push_back(ParseSuction(tool, where));
        } else {
          throw InputError(
              fmt::format("{}: unknown tool kind \"{}\" (known: gripper, suction)", where, kind));
        }
      }
    } else {
      throw InputError(fmt::format("{}: unknown field '{}'", source, key));
    }
  }
  if (!tools_seen || (!options.use_gripper && options.suction.empty())) {
    throw InputError(
        fmt::format("{}: the cell has no tools (give \"tools\": [...] with a "
                    "\"gripper\" or a \"suction\" cup)",
                    source));
  }
  return options;
}

ContactOptions LoadToolsFile(const std::filesystem::path& path, ContactOptions base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read the tool file", path.string()));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseToolsJson(buffer.str(), path.string(), std::move(base));
}

}  // namespace assemble::contact
