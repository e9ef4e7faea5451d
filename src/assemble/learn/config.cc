#include "assemble/learn/config.h"

#include <nlohmann/json.hpp>

#include "assemble/common/error.h"

namespace assemble::learn {

const char* ToString(AuxHead head) {
  switch (head) {
    case AuxHead::kPose:
      return "pose";
    case AuxHead::kNone:
      return "none";
    case AuxHead::kSegmentation:
      return "seg";
  }
  return "?";
}

AuxHead AuxHeadFromString(const std::string& name) {
  if (name == "pose") return AuxHead::kPose;
  if (name == "none") return AuxHead::kNone;
  if (name == "seg") return AuxHead::kSegmentation;
  throw InputError(fmt::format("unknown auxiliary head '{}' (expected pose, none or seg)", name));
}

PastConfig SmallConfig() { return PastConfig{}; }

PastConfig PaperConfig() {
  PastConfig c;
  c.hidden = 256;
  c.layers = 8;
  c.heads = 8;
  c.feedforward = 512;
  c.knn = 20;
  c.edge_channels = {64, 64, 128, 256};
  c.target_points = 1024;
  c.part_points = 512;
  return c;
}

PastConfig ConfigByName(const std::string& name) {
  if (name == "small") return SmallConfig();
  if (name == "paper") return PaperConfig();
  throw InputError(fmt::format("unknown configuration '{}' (expected small or paper)", name));
}

void ValidateConfig(const PastConfig& c, const std::string& source) {
  const auto in = [](int v, int lo, int hi) { return v >= lo && v <= hi; };
  ASSEMBLE_INPUT_UNLESS(in(c.hidden, 1, 4096), "{}: hidden {} out of range 1..4096", source,
                        c.hidden);
  ASSEMBLE_INPUT_UNLESS(in(c.layers, 0, 64), "{}: layers {} out of range 0..64", source, c.layers);
  ASSEMBLE_INPUT_UNLESS(in(c.heads, 1, 64) && c.hidden % c.heads == 0,
                        "{}: heads {} must divide hidden {}", source, c.heads, c.hidden);
  ASSEMBLE_INPUT_UNLESS(in(c.feedforward, 1, 16384), "{}: feedforward {} out of range", source,
                        c.feedforward);
  ASSEMBLE_INPUT_UNLESS(in(c.knn, 1, 256), "{}: knn {} out of range 1..256", source, c.knn);
  ASSEMBLE_INPUT_UNLESS(!c.edge_channels.empty() && c.edge_channels.size() <= 16,
                        "{}: edge_channels must list 1..16 widths", source);
  for (int w : c.edge_channels) {
    ASSEMBLE_INPUT_UNLESS(in(w, 1, 4096), "{}: edge channel width {} out of range", source, w);
  }
  ASSEMBLE_INPUT_UNLESS(in(c.target_points, 2, 1 << 16), "{}: target_points {} out of range",
                        source, c.target_points);
  ASSEMBLE_INPUT_UNLESS(in(c.part_points, 2, 1 << 16), "{}: part_points {} out of range", source,
                        c.part_points);
  ASSEMBLE_INPUT_UNLESS(c.aux_weight >= 0 && c.aux_weight < 1e6, "{}: aux_weight {} out of range",
                        source, c.aux_weight);
}

std::string ConfigToJson(const PastConfig& c) {
  nlohmann::json j;
  j["hidden"] = c.hidden;
  j["layers"] = c.layers;
  j["heads"] = c.heads;
  j["feedforward"] = c.feedforward;
  j["knn"] = c.knn;
  j["edge_channels"] = c.edge_channels;
  j["target_points"] = c.target_points;
  j["part_points"] = c.part_points;
  j["aux"] = ToString(c.aux);
  j["aux_weight"] = c.aux_weight;
  return j.dump();
}

PastConfig ConfigFromJson(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: configuration is not valid JSON ({})", source, e.what()));
  }
  ASSEMBLE_INPUT_UNLESS(j.is_object(), "{}: configuration is not a JSON object", source);
  PastConfig c;
  try {
    c.hidden = j.at("hidden").get<int>();
    c.layers = j.at("layers").get<int>();
    c.heads = j.at("heads").get<int>();
    c.feedforward = j.at("feedforward").get<int>();
    c.knn = j.at("knn").get<int>();
    c.edge_channels = j.at("edge_channels").get<std::vector<int>>();
    c.target_points = j.at("target_points").get<int>();
    c.part_points = j.at("part_points").get<int>();
    c.aux = AuxHeadFromString(j.at("aux").get<std::string>());
    c.aux_weight = j.at("aux_weight").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: bad configuration field ({})", source, e.what()));
  }
  ValidateConfig(c, source);
  return c;
}

}  // namespace assemble::learn
